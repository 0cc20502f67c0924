//! Following people across frames: which detection of each frame is whom.
//!
//! OpenPose writes no track ids, and a crowd clip has many people in every
//! frame. [`track`] links each frame's detections to the tracks of the frames
//! before by the Hungarian assignment ([`assign`]) on a torso-normalized
//! keypoint distance to each track's constant-velocity prediction. A detection
//! no track claims starts a track; a track unseen for more than
//! [`TrackParams::max_gap`] frames ends, and a shorter occlusion is bridged,
//! the frames in between left empty. Files that give track ids (COCO
//! `track_id`, AlphaPose `idx`) are grouped by them instead (docs/cli.md).

use nalgebra::Point2;
use skeleton::{Joint, NUM_JOINTS, Pose2};

use crate::keypoints::Person;

/// How [`track`] links detections.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackParams {
    /// A track unseen for more frames than this ends: an occlusion up to this
    /// long is bridged. Default: 15 (half a second at 30 frames per second).
    pub max_gap: usize,
    /// A detection joins a track only within this mean keypoint distance of
    /// the track's prediction, in torso sizes. Default: 0.6.
    pub gate: f64,
    /// The gate widens by this many torso sizes for every frame the track has
    /// gone unseen, beyond the first. Default: 0.1.
    pub gate_per_frame: f64,
}

impl Default for TrackParams {
    fn default() -> Self {
        Self { max_gap: 15, gate: 0.6, gate_per_frame: 0.1 }
    }
}

/// One person followed through the clip.
#[derive(Clone, Debug)]
pub struct Track {
    /// The file's track id where it gives them, else 0, 1, ... in order of
    /// first appearance.
    pub id: i64,
    /// One pose per input frame: empty (no joint) where this person is unseen.
    pub frames: Vec<Pose2>,
    /// Frames in which this person is seen.
    pub seen: usize,
    /// Mean torso size over the frames seen, pixels (how large the person is).
    pub mean_size_px: f64,
}

/// A pose's torso size in pixels: the largest of Neck to Waist and the
/// shoulder and hip widths, else a third of its keypoints' bounding-box
/// diagonal; `None` without two keypoints.
pub fn torso_size_px(pose: &Pose2) -> Option<f64> {
    use Joint::*;
    let d = |a: Joint, b: Joint| Some((pose.get(a)?.pixel() - pose.get(b)?.pixel()).norm());
    let torso = [d(Neck, Waist), d(LeftShoulder, RightShoulder), d(LeftHip, RightHip)]
        .into_iter()
        .flatten()
        .fold(0.0f64, f64::max);
    if torso > 1e-9 {
        return Some(torso);
    }
    let points: Vec<Point2<f64>> = pose.joints.iter().flatten().map(|k| k.pixel()).collect();
    if points.len() < 2 {
        return None;
    }
    let (mut lo, mut hi) = (points[0], points[0]);
    for p in &points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    Some((hi - lo).norm() / 3.0).filter(|s| *s > 1e-9)
}

/// The mean distance between the keypoints two poses both show, in torso
/// sizes (the larger of the two); `None` with fewer than four in common.
pub fn pose_distance(a: &Pose2, b: &Pose2) -> Option<f64> {
    let scale = torso_size_px(a)?.max(torso_size_px(b)?);
    let (mut sum, mut n) = (0.0, 0usize);
    for (p, q) in a.joints.iter().zip(&b.joints) {
        if let (Some(p), Some(q)) = (p, q) {
            sum += (p.pixel() - q.pixel()).norm();
            n += 1;
        }
    }
    (n >= 4).then(|| sum / n as f64 / scale)
}

/// The assignment of rows to columns of `cost` (row-major, `rows x cols`) of
/// least total cost, each row to at most one column and each column to at
/// most one row, as many pairs as the smaller side: the Hungarian method
/// (Kuhn-Munkres with potentials), `O(n^2 m)`. Returns, per row, its column.
///
/// # Panics
///
/// If `cost.len() != rows * cols`.
pub fn assign(cost: &[f64], rows: usize, cols: usize) -> Vec<Option<usize>> {
    assert_eq!(cost.len(), rows * cols, "cost must be rows x cols");
    if rows == 0 || cols == 0 {
        return vec![None; rows];
    }
    // The method wants rows <= cols: solve the transpose otherwise.
    if rows > cols {
        let t: Vec<f64> = (0..cols * rows).map(|i| cost[(i % rows) * cols + i / rows]).collect();
        let by_col = assign(&t, cols, rows);
        let mut out = vec![None; rows];
        for (c, r) in by_col.iter().enumerate() {
            if let Some(r) = r {
                out[*r] = Some(c);
            }
        }
        return out;
    }
    let (n, m) = (rows, cols);
    let a = |i: usize, j: usize| cost[(i - 1) * m + (j - 1)];
    // 1-based, after e-maxx: u, v potentials, p[j] the row matched to column j.
    let mut u = vec![0.0; n + 1];
    let mut v = vec![0.0; m + 1];
    let mut p = vec![0usize; m + 1];
    let mut way = vec![0usize; m + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0;
        let mut minv = vec![f64::INFINITY; m + 1];
        let mut used = vec![false; m + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0;
            for j in 1..=m {
                if !used[j] {
                    let cur = a(i0, j) - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=m {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut out = vec![None; n];
    for j in 1..=m {
        if p[j] != 0 {
            out[p[j] - 1] = Some(j - 1);
        }
    }
    out
}

/// A track being built.
struct Open {
    frames: Vec<Pose2>,
    /// The last two frames seen, latest first.
    last: usize,
    before: Option<usize>,
}

impl Open {
    /// The pose expected at frame `t`: the last one moved on at the velocity
    /// of the last two sightings, joint by joint where both show it.
    fn predict(&self, t: usize) -> Pose2 {
        let last = &self.frames[self.last];
        let Some(b) = self.before else { return *last };
        let prev = &self.frames[b];
        let mut out = *last;
        let k = (t - self.last) as f64 / (self.last - b) as f64;
        for j in 0..NUM_JOINTS {
            if let (Some(p), Some(q)) = (last.joints[j], prev.joints[j]) {
                let moved = p.pixel() + (p.pixel() - q.pixel()) * k;
                out.joints[j] = skeleton::Keypoint::new(moved, p.confidence());
            }
        }
        out
    }
}

/// Follows every person of `people` (per frame, its detections) through the
/// clip. Without track ids in the file, detections are linked frame by frame
/// (see the module documentation); with them, grouped by id. Tracks come in
/// order of first appearance, each with one pose per frame.
pub fn track(people: &[Vec<Person>], p: &TrackParams) -> Vec<Track> {
    let frames = people.len();
    let with_ids = people.iter().flatten().next().is_some()
        && people.iter().flatten().all(|d| d.track.is_some());
    let mut tracks: Vec<(i64, Vec<Pose2>)> = Vec::new();
    if with_ids {
        for (t, dets) in people.iter().enumerate() {
            for d in dets {
                let id = d.track.unwrap_or_default();
                let k = match tracks.iter().position(|(i, _)| *i == id) {
                    Some(k) => k,
                    None => {
                        tracks.push((id, vec![Pose2::default(); frames]));
                        tracks.len() - 1
                    }
                };
                // The same id twice in one frame: keep the one that shows more.
                if tracks[k].1[t].detected() < d.pose.detected() {
                    tracks[k].1[t] = d.pose;
                }
            }
        }
    } else {
        let mut open: Vec<Open> = Vec::new();
        for (t, dets) in people.iter().enumerate() {
            let dets: Vec<&Pose2> =
                dets.iter().map(|d| &d.pose).filter(|d| torso_size_px(d).is_some()).collect();
            let live: Vec<usize> =
                (0..open.len()).filter(|&k| t - open[k].last <= p.max_gap + 1).collect();
            // Cost of each live track against each detection; outside the gate
            // a large constant, so the assignment never prefers it.
            const FAR: f64 = 1e6;
            let mut cost = vec![FAR; live.len() * dets.len()];
            for (r, &k) in live.iter().enumerate() {
                let predicted = open[k].predict(t);
                let gate = p.gate + p.gate_per_frame * (t - open[k].last - 1) as f64;
                for (c, d) in dets.iter().enumerate() {
                    if let Some(x) = pose_distance(&predicted, d).filter(|x| *x <= gate) {
                        cost[r * dets.len() + c] = x;
                    }
                }
            }
            let pairs = assign(&cost, live.len(), dets.len());
            let mut taken = vec![false; dets.len()];
            for (r, c) in pairs.iter().enumerate() {
                if let Some(c) = *c
                    && cost[r * dets.len() + c] < FAR
                {
                    let o = &mut open[live[r]];
                    o.frames[t] = *dets[c];
                    o.before = Some(o.last);
                    o.last = t;
                    taken[c] = true;
                }
            }
            for (c, d) in dets.iter().enumerate() {
                if !taken[c] {
                    let mut f = vec![Pose2::default(); frames];
                    f[t] = **d;
                    open.push(Open { frames: f, last: t, before: None });
                }
            }
        }
        tracks = open.into_iter().enumerate().map(|(i, o)| (i as i64, o.frames)).collect();
    }
    let first = |f: &[Pose2]| f.iter().position(|p| p.detected() > 0).unwrap_or(usize::MAX);
    tracks.sort_by_key(|(id, f)| (first(f), *id));
    tracks
        .into_iter()
        .map(|(id, frames)| {
            let sizes: Vec<f64> = frames.iter().filter_map(torso_size_px).collect();
            Track {
                id,
                seen: frames.iter().filter(|f| f.detected() > 0).count(),
                mean_size_px: sizes.iter().sum::<f64>() / sizes.len().max(1) as f64,
                frames,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The least total cost over every assignment, by brute force.
    fn brute(cost: &[f64], rows: usize, cols: usize) -> f64 {
        fn go(cost: &[f64], rows: usize, cols: usize, r: usize, used: &mut Vec<bool>) -> f64 {
            if r == rows {
                return 0.0;
            }
            let mut best = f64::INFINITY;
            // A row may stay unassigned only when the columns run out.
            let free = used.iter().filter(|u| !**u).count();
            if rows - r > free {
                best = go(cost, rows, cols, r + 1, used);
            }
            for c in 0..cols {
                if !used[c] {
                    used[c] = true;
                    best = best.min(cost[r * cols + c] + go(cost, rows, cols, r + 1, used));
                    used[c] = false;
                }
            }
            best
        }
        go(cost, rows, cols, 0, &mut vec![false; cols])
    }

    proptest! {
        #[test]
        fn the_assignment_is_optimal_and_one_to_one(
            rows in 0usize..6,
            cols in 0usize..6,
            seed in proptest::collection::vec(0.0f64..10.0, 36),
        ) {
            let cost: Vec<f64> = seed[..rows * cols].to_vec();
            let a = assign(&cost, rows, cols);
            prop_assert_eq!(a.len(), rows);
            let cols_used: Vec<usize> = a.iter().flatten().copied().collect();
            let mut unique = cols_used.clone();
            unique.sort_unstable();
            unique.dedup();
            prop_assert_eq!(unique.len(), cols_used.len());
            prop_assert_eq!(cols_used.len(), rows.min(cols));
            let total: f64 = a.iter().enumerate().filter_map(|(r, c)| c.map(|c| cost[r * cols + c])).sum();
            prop_assert!((total - brute(&cost, rows, cols)).abs() < 1e-9);
        }
    }
}
