//! Step 1 of Algorithm 1: bone proportions from 2D sequences (Section 3.1.1,
//! Eqs. 1-4) and bone lengths at the supposed depth (Section 3.1.2, Eqs. 5-6).

use camera::Camera;
use skeleton::{Bone, Joint, NUM_BONES, Pose2};

use crate::error::Error;
use crate::params::Params;

/// Bone proportions recovered from any number of actions, each seen from any
/// number of views, each a sequence of 2D frames (Eqs. 1-4).
///
/// Per view, bone `i`'s proportion is `max_f l_i / max_f l_0` over the frames
/// where it is detected (or, with `proportion_ratio_of_maxima` off, Eq. 1
/// literally: `max_f (l_i / l_0)`); per action, views are averaged (Eq. 2) or,
/// with `proportion_view_max`, the largest view value is taken (the view that
/// foreshortens the bone least),
/// actions are averaged (Eq. 3), and actions whose proportions deviate from the
/// average by more than `alpha` (summed absolute difference, Eq. 4) are dropped
/// and the rest re-averaged. With `symmetric_proportions`, left and right bones
/// share the mean of their two values. With `proportion_prior`, when no action
/// is seen from more than one view, each bone is at least the prior's. The
/// spine (bone 0) is 1.
///
/// # Errors
///
/// [`Error::Proportions`] if no view shows the spine and every bone at least once.
pub fn recover_proportions<A, V>(actions: &[A], params: &Params) -> Result<[f64; NUM_BONES], Error>
where
    A: AsRef<[V]>,
    V: AsRef<[Pose2]>,
{
    let mut per_action = Vec::new();
    // Whether some action is seen from more than one view.
    let mut several_views = false;
    for views in actions.iter().map(AsRef::as_ref) {
        let mut sum = [0.0f64; NUM_BONES];
        let mut count = [0usize; NUM_BONES];
        let mut seen = 0;
        for frames in views.iter().map(AsRef::as_ref) {
            if let Some(s) = view_proportions(
                frames,
                params.proportion_ratio_of_maxima,
                params.proportion_quantile,
            ) {
                seen += 1;
                several_views |= seen > 1;
                for i in 0..NUM_BONES {
                    if let Some(v) = s[i] {
                        if params.proportion_view_max {
                            sum[i] = sum[i].max(v);
                            count[i] = 1;
                        } else {
                            sum[i] += v;
                            count[i] += 1;
                        }
                    }
                }
            }
        }
        if count.iter().all(|&c| c > 0) {
            let mut s = [0.0; NUM_BONES];
            for i in 0..NUM_BONES {
                s[i] = sum[i] / count[i] as f64;
            }
            per_action.push(s);
        }
    }
    if per_action.is_empty() {
        return Err(Error::Proportions("no view shows the spine and every bone".into()));
    }
    let mean = |set: &[&[f64; NUM_BONES]]| {
        let mut m = [0.0; NUM_BONES];
        for s in set {
            for i in 0..NUM_BONES {
                m[i] += s[i] / set.len() as f64;
            }
        }
        m
    };
    let all: Vec<&[f64; NUM_BONES]> = per_action.iter().collect();
    let first = mean(&all);
    let kept: Vec<&[f64; NUM_BONES]> = per_action
        .iter()
        .filter(|s| {
            s.iter().zip(&first).map(|(a, b)| (a - b).abs()).sum::<f64>()
                <= params.proportion_outlier
        })
        .collect();
    let mut s = if kept.is_empty() { first } else { mean(&kept) };
    if params.symmetric_proportions {
        let copy = s;
        for b in Bone::all() {
            s[b.index()] = 0.5 * (copy[b.index()] + copy[b.mirror().index()]);
        }
    }
    if let Some(prior) = params.proportion_prior.as_ref().filter(|_| !several_views) {
        for (v, p) in s.iter_mut().zip(prior) {
            *v = v.max(*p);
        }
    }
    if params.proportion_bounds {
        anthropometric_bounds(&mut s);
    }
    Ok(s)
}

/// Lower bounds on limb proportions, each `(bone, reference, ratio)`: bone >=
/// ratio x reference, with the reference `None` for the spine (proportion 1).
///
/// From Winter's segment lengths as fractions of the standing height `H`
/// (D. A. Winter, *Biomechanics and Motor Control of Human Movement*, 4th ed.,
/// 2009, Figure 4.1): thigh 0.245 H, shank 0.246 H, upper arm 0.186 H, forearm
/// 0.146 H, hip joint to shoulder 0.288 H. The ratios are those of the table
/// with a margin for other people and for other keypoint definitions: thigh and
/// shin within 10 % of each other, the upper arm at least 0.95 of the forearm
/// and the forearm at least 0.75 of the upper arm, the thigh and shin at least
/// 0.75 of the spine (Winter: 0.85), the upper arm 0.5 (0.65) and the forearm
/// 0.4 (0.51). None binds for the true proportions of any Human3.6M subject.
/// 2D lengths only ever underestimate a bone (foreshortening), so the bounds
/// only raise: they catch a limb that one clip never shows side-on.
const LIMB_BOUNDS: [(Joint, Option<Joint>, f64); 16] = {
    use Joint::*;
    [
        (LeftKnee, None, 0.75),
        (RightKnee, None, 0.75),
        (LeftAnkle, None, 0.75),
        (RightAnkle, None, 0.75),
        (LeftElbow, None, 0.5),
        (RightElbow, None, 0.5),
        (LeftWrist, None, 0.4),
        (RightWrist, None, 0.4),
        (LeftKnee, Some(LeftAnkle), 0.9),
        (RightKnee, Some(RightAnkle), 0.9),
        (LeftAnkle, Some(LeftKnee), 0.9),
        (RightAnkle, Some(RightKnee), 0.9),
        (LeftElbow, Some(LeftWrist), 0.95),
        (RightElbow, Some(RightWrist), 0.95),
        (LeftWrist, Some(LeftElbow), 0.75),
        (RightWrist, Some(RightElbow), 0.75),
    ]
};

/// Raises limb proportions to [`LIMB_BOUNDS`] (bones named by their child joint).
fn anthropometric_bounds(s: &mut [f64; NUM_BONES]) {
    let bone = |j: Joint| j.index() - 1;
    for (b, reference, ratio) in LIMB_BOUNDS {
        let r = reference.map_or(1.0, |r| s[bone(r)]);
        s[bone(b)] = s[bone(b)].max(ratio * r);
    }
}

/// One view's proportions; `None` if the spine is never seen.
///
/// With `ratio_of_maxima`, bone `i`'s value is `q_f l_i / q_f l_0`, `q` the
/// `quantile` of the per-frame 2D lengths (1: the maximum of Eq. 1).
fn view_proportions(
    frames: &[Pose2],
    ratio_of_maxima: bool,
    quantile: f64,
) -> Option<[Option<f64>; NUM_BONES]> {
    let mut lengths: [Vec<f64>; NUM_BONES] = std::array::from_fn(|_| Vec::new());
    let mut max_ratio = [None::<f64>; NUM_BONES];
    for f in frames {
        let l = f.bone_lengths_px();
        for i in 0..NUM_BONES {
            if let Some(v) = l[i] {
                lengths[i].push(v);
            }
        }
        if let Some(spine) = l[0].filter(|&s| s > 1e-9) {
            for i in 0..NUM_BONES {
                if let Some(v) = l[i] {
                    let r = v / spine;
                    max_ratio[i] = Some(max_ratio[i].map_or(r, |m: f64| m.max(r)));
                }
            }
        }
    }
    let q = |v: &mut Vec<f64>| quantile_of(v, quantile);
    let spine = q(&mut lengths[0]).filter(|&s| s > 1e-9)?;
    let mut out = [None; NUM_BONES];
    for i in 0..NUM_BONES {
        out[i] = if ratio_of_maxima { q(&mut lengths[i]).map(|l| l / spine) } else { max_ratio[i] };
    }
    Some(out)
}

/// The spine length at the supposed depth (Eq. 5, with its sign corrected),
/// over the frames that show the six joints it uses: their mean (the paper) with
/// `quantile: None`, else that quantile of the per-frame values.
///
/// Per frame, with `n(J)` the undistorted normalized image point of joint `J`:
/// `L0 = d |(n(Neck) - n(Waist)) + 0.5 (n(LShoulder) + n(RShoulder) - n(LHip) - n(RHip))| / 2`,
/// the mean of the Neck–Waist and shoulder–hip distances at depth `d`. The
/// paper's Eq. 5 writes `R0 - R1`, which points the other way and cancels the
/// second term (paper notes, point 3).
///
/// # Errors
///
/// [`Error::Proportions`] if no frame shows all six joints.
pub fn spine_length_at_depth(
    frames: &[Pose2],
    camera: &Camera,
    depth_m: f64,
    quantile: Option<f64>,
) -> Result<f64, Error> {
    let mut values: Vec<f64> =
        frames.iter().filter_map(|f| torso_size(f, camera)).map(|s| depth_m * s).collect();
    if values.is_empty() {
        return Err(Error::Proportions(
            "no frame shows the waist, neck, shoulders and hips".into(),
        ));
    }
    Ok(match quantile {
        None => values.iter().sum::<f64>() / values.len() as f64,
        Some(q) => quantile_of(&mut values, q).unwrap_or(0.0),
    })
}

/// The `q` quantile of `values` (sorted in place): the value at the nearest
/// rank, `round((n - 1) q)`; `None` if there are none.
pub(crate) fn quantile_of(values: &mut [f64], q: f64) -> Option<f64> {
    values.sort_by(f64::total_cmp);
    quantile_sorted(values, q)
}

/// [`quantile_of`] values already in ascending order.
pub(crate) fn quantile_sorted(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    Some(sorted[((sorted.len() - 1) as f64 * q).round() as usize])
}

/// One frame's term of Eq. 5 at depth 1 (normalized units), if it shows the
/// Waist, Neck, both shoulders and both hips.
pub(crate) fn torso_size(frame: &Pose2, camera: &Camera) -> Option<f64> {
    use Joint::*;
    let point =
        |j: Joint| frame.get(j).and_then(|k| camera.normalized(&k.pixel()).ok()).map(|p| p.coords);
    let (w, nk, ls, rs, lh, rh) = (
        point(Waist)?,
        point(Neck)?,
        point(LeftShoulder)?,
        point(RightShoulder)?,
        point(LeftHip)?,
        point(RightHip)?,
    );
    Some(((nk - w) + 0.5 * (ls + rs - lh - rh)).norm() / 2.0)
}

/// Default human proportions, for when the input cannot give them (a single
/// image, a clip too short for Step 1): Drillis and Contini's segment lengths as
/// fractions of standing height `H` (1966), as tabulated by Winter, *Biomechanics
/// and Motor Control of Human Movement* (4th ed., 2009), Fig. 4.1.
///
/// With the hip joints at `0.530 H`, the knees at `0.285 H`, the ankles at
/// `0.039 H` and the shoulders at `0.818 H`: the spine (Waist to Neck) is
/// `0.288 H`, the thigh `0.245 H`, the shin `0.246 H`, the upper arm `0.186 H`,
/// the forearm `0.146 H`; half the shoulder width `0.259 H / 2` and half the hip
/// width `0.191 H / 2`; the Neck to the face (the nose, between the eyes at
/// `0.936 H` and the chin at `0.870 H`) about `0.082 H`, to the head top
/// `0.182 H`. Divided by the spine, as [`recover_proportions`] returns them.
///
/// These are anatomical landmarks, close to what image keypoint detectors are
/// trained on (COCO's hips and shoulders are the joints' surface positions); a
/// motion-capture skeleton with joint centres inside the body (Human3.6M's) has
/// narrower hips and shoulders, and Step 1 from a clip is better there
/// (docs/results.md measured both).
pub fn default_proportions(head: skeleton::HeadPoint) -> [f64; NUM_BONES] {
    const H_SPINE: f64 = 0.288;
    let neck_head = match head {
        skeleton::HeadPoint::Face => 0.082,
        skeleton::HeadPoint::Top => 0.182,
    };
    let (shoulder, upper, fore) = (0.259 / 2.0, 0.186, 0.146);
    let (hip, thigh, shin) = (0.191 / 2.0, 0.245, 0.246);
    [
        H_SPINE, neck_head, shoulder, upper, fore, shoulder, upper, fore, hip, thigh, shin, hip,
        thigh, shin,
    ]
    .map(|l| l / H_SPINE)
}

/// Bone lengths from proportions and a spine length (Eq. 6: `L_j = s_j L_0`).
pub fn bone_lengths(proportions: &[f64; NUM_BONES], spine_m: f64) -> [f64; NUM_BONES] {
    proportions.map(|s| s * spine_m)
}

/// Bone lengths for a person of known standing height, from proportions: the
/// height is taken as `1.1 (shin + thigh + spine + neck-head)`, the chain from
/// ankle to the model's Head plus about a tenth for the feet and the crown.
/// An approximation for users who know the height and nothing else. Only the
/// ratios count, so `proportions` may be bone lengths at any scale.
pub fn lengths_for_height(proportions: &[f64; NUM_BONES], height_m: f64) -> [f64; NUM_BONES] {
    let chain = proportions[Joint::LeftAnkle.index() - 1]
        + proportions[Joint::LeftKnee.index() - 1]
        + proportions[0]
        + proportions[Joint::Head.index() - 1];
    bone_lengths(proportions, height_m / (1.1 * chain))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_proportions_are_symmetric_and_inside_the_limb_bounds() {
        for head in [skeleton::HeadPoint::Face, skeleton::HeadPoint::Top] {
            let p = default_proportions(head);
            assert_eq!(p[0], 1.0);
            let bone = |j: Joint| p[j.index() - 1];
            for &(l, r) in crate::robust::CHAINS.iter().flatten() {
                assert_eq!(bone(l), bone(r));
            }
            // The table satisfies the bounds Step 1 enforces: raising changes nothing.
            let mut raised = p;
            anthropometric_bounds(&mut raised);
            assert_eq!(raised, p);
            // Winter's 0.245 H thigh against a 0.288 H spine.
            assert!((bone(Joint::LeftKnee) - 0.245 / 0.288).abs() < 1e-12);
        }
        let (face, top) = (
            default_proportions(skeleton::HeadPoint::Face),
            default_proportions(skeleton::HeadPoint::Top),
        );
        assert!(face[1] < top[1]);
    }
}
