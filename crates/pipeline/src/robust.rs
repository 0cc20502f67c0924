//! Detector faults the lifter guards against before it solves a frame:
//! left/right label swaps and jumps (docs/reliability.md).

use nalgebra::Point2;
use skeleton::{Joint, Pose2};

/// The left and right chains whose labels a detector swaps: the arms (with
/// the shoulders) and the legs (with the hips).
pub(crate) const CHAINS: [[(Joint, Joint); 3]; 2] = [
    [
        (Joint::LeftShoulder, Joint::RightShoulder),
        (Joint::LeftElbow, Joint::RightElbow),
        (Joint::LeftWrist, Joint::RightWrist),
    ],
    [
        (Joint::LeftHip, Joint::RightHip),
        (Joint::LeftKnee, Joint::RightKnee),
        (Joint::LeftAnkle, Joint::RightAnkle),
    ],
];

/// A swap is undone when the swapped labels are closer to the previous frame
/// than this fraction of the distance of the labels as given.
pub(crate) const SWAP_RATIO: f64 = 0.3;
/// ... and the labels as given moved, per joint pair, by more than this
/// fraction of the torso's 2D size: below it the two limbs are too close
/// together (crossing legs, arms at the sides seen from the side) to tell.
pub(crate) const SWAP_MIN_MOTION: f64 = 0.1;

fn pixel(frame: &Pose2, j: Joint) -> Option<Point2<f64>> {
    frame.get(j).map(|k| k.pixel())
}

/// A chain's labels are swapped back for at most this many frames in a row;
/// then the detector's labels are taken as they come. Continuity alone cannot
/// tell which labelling is right, only that it changed: this bounds the damage
/// when the reference itself was wrong (a sequence that starts swapped) or the
/// detector changed its labelling for good.
pub(crate) const SWAP_MAX_RUN: u32 = 50;

/// Undoes left/right label swaps of each chain against the previous frame;
/// `torso_px` is the torso's 2D size, `runs` counts per chain the frames in a
/// row it was swapped back. Returns, per chain (arms, legs), whether its labels
/// were swapped back.
pub(crate) fn undo_swaps(
    frame: &mut Pose2,
    previous: &Pose2,
    torso_px: f64,
    runs: &mut [u32; 2],
) -> [bool; 2] {
    let mut out = [false; 2];
    for (c, chain) in CHAINS.iter().enumerate() {
        let (mut given, mut swapped, mut pairs) = (0.0, 0.0, 0usize);
        for &(l, r) in chain {
            let (Some(cl), Some(cr), Some(pl), Some(pr)) =
                (pixel(frame, l), pixel(frame, r), pixel(previous, l), pixel(previous, r))
            else {
                continue;
            };
            given += (cl - pl).norm() + (cr - pr).norm();
            swapped += (cl - pr).norm() + (cr - pl).norm();
            pairs += 1;
        }
        let swap = pairs > 0
            && swapped < SWAP_RATIO * given
            && given > SWAP_MIN_MOTION * torso_px * 2.0 * pairs as f64;
        if swap && runs[c] < SWAP_MAX_RUN {
            for &(l, r) in chain {
                frame.joints.swap(l.index(), r.index());
            }
            out[c] = true;
            runs[c] += 1;
        } else {
            runs[c] = 0;
        }
    }
    out
}

/// Where each joint seen in both frames is heading: `2 previous - before`;
/// a joint seen only in `previous` stays where it was.
pub(crate) fn predict(previous: &Pose2, before: &Pose2) -> Pose2 {
    let mut out = *previous;
    for (o, b) in out.joints.iter_mut().zip(&before.joints) {
        if let (Some(p), Some(b)) = (o.as_ref(), b) {
            let moved = p.pixel() + (p.pixel() - b.pixel());
            *o = skeleton::Keypoint::new(moved, p.confidence()).or(*o);
        }
    }
    out
}

/// The median 2D displacement of the joints seen in both frames, in torso
/// sizes; `None` if fewer than three joints are seen in both.
pub(crate) fn jump(frame: &Pose2, previous: &Pose2, torso_px: f64) -> Option<f64> {
    let mut d = [0.0f64; skeleton::NUM_JOINTS];
    let mut n = 0;
    for j in Joint::ALL {
        if let (Some(a), Some(b)) = (pixel(frame, j), pixel(previous, j)) {
            d[n] = (a - b).norm();
            n += 1;
        }
    }
    if n < 3 || torso_px.is_nan() || torso_px <= 0.0 {
        return None;
    }
    let d = &mut d[..n];
    d.sort_by(f64::total_cmp);
    Some(d[n / 2] / torso_px)
}

/// The 2D size of the torso in pixels: the mean of the Neck-Waist distance and
/// the shoulder-to-hip midpoint distance (Eq. 5 in pixels).
pub(crate) fn torso_px(frame: &Pose2) -> Option<f64> {
    use Joint::*;
    let (w, n) = (pixel(frame, Waist)?, pixel(frame, Neck)?);
    let mid = |a, b| Some(nalgebra::center(&pixel(frame, a)?, &pixel(frame, b)?));
    let spine = (n - w).norm();
    match (mid(LeftShoulder, RightShoulder), mid(LeftHip, RightHip)) {
        (Some(s), Some(h)) => Some(0.5 * (spine + (s - h).norm())),
        _ => Some(spine),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skeleton::Keypoint;

    fn pose(points: &[(Joint, f64, f64)]) -> Pose2 {
        let mut p = Pose2::default();
        for &(j, x, y) in points {
            p.joints[j.index()] = Keypoint::new(Point2::new(x, y), 1.0);
        }
        p
    }

    fn standing(dx: f64) -> Pose2 {
        use Joint::*;
        pose(&[
            (Waist, 100.0 + dx, 200.0),
            (Neck, 100.0 + dx, 100.0),
            (LeftShoulder, 130.0 + dx, 100.0),
            (RightShoulder, 70.0 + dx, 100.0),
            (LeftElbow, 140.0 + dx, 150.0),
            (RightElbow, 60.0 + dx, 150.0),
            (LeftWrist, 145.0 + dx, 200.0),
            (RightWrist, 55.0 + dx, 200.0),
            (LeftHip, 115.0 + dx, 200.0),
            (RightHip, 85.0 + dx, 200.0),
            (LeftKnee, 118.0 + dx, 280.0),
            (RightKnee, 82.0 + dx, 280.0),
            (LeftAnkle, 120.0 + dx, 360.0),
            (RightAnkle, 80.0 + dx, 360.0),
        ])
    }

    #[test]
    fn a_swapped_chain_is_swapped_back_and_motion_is_not_a_swap() {
        let previous = standing(0.0);
        let torso = torso_px(&previous).unwrap();
        assert!((torso - 100.0).abs() < 1e-9);
        // A step sideways is motion, not a swap.
        let mut moved = standing(4.0);
        assert_eq!(undo_swaps(&mut moved, &previous, torso, &mut [0; 2]), [false, false]);
        assert_eq!(moved, standing(4.0));
        // The detector swaps the arms' labels.
        let mut swapped = standing(1.0);
        for (l, r) in CHAINS[0] {
            swapped.joints.swap(l.index(), r.index());
        }
        assert_eq!(undo_swaps(&mut swapped, &previous, torso, &mut [0; 2]), [true, false]);
        assert_eq!(swapped, standing(1.0));
    }

    #[test]
    fn limbs_too_close_together_are_left_alone() {
        use Joint::*;
        // Side view: the legs nearly overlap, so their labels cannot be judged.
        let a = pose(&[
            (Waist, 0.0, 0.0),
            (Neck, 0.0, -100.0),
            (LeftHip, 2.0, 0.0),
            (RightHip, -2.0, 0.0),
            (LeftKnee, 3.0, 80.0),
            (RightKnee, -3.0, 80.0),
        ]);
        let mut b = pose(&[
            (Waist, 0.0, 0.0),
            (Neck, 0.0, -100.0),
            (LeftHip, -2.0, 0.0),
            (RightHip, 2.0, 0.0),
            (LeftKnee, -3.0, 80.0),
            (RightKnee, 3.0, 80.0),
        ]);
        assert_eq!(undo_swaps(&mut b, &a, 100.0, &mut [0; 2]), [false, false]);
    }

    #[test]
    fn after_the_longest_run_the_detector_labels_are_taken() {
        let mut runs = [SWAP_MAX_RUN, 0];
        let mut far = standing(0.0);
        for (l, r) in CHAINS[0] {
            far.joints.swap(l.index(), r.index());
        }
        let before = far;
        assert_eq!(undo_swaps(&mut far, &standing(0.0), 100.0, &mut runs), [false, false]);
        assert_eq!((far, runs), (before, [0, 0]));
        // And the next swap is undone again, counting from one.
        let mut again = before;
        assert_eq!(undo_swaps(&mut again, &standing(0.0), 100.0, &mut runs), [true, false]);
        assert_eq!(runs, [1, 0]);
    }

    #[test]
    fn jumps_are_measured_in_torso_sizes() {
        let a = standing(0.0);
        assert_eq!(jump(&standing(50.0), &a, 100.0), Some(0.5));
        assert_eq!(jump(&a, &a, 100.0), Some(0.0));
        assert_eq!(jump(&Pose2::default(), &a, 100.0), None);
    }
}
