//! Following people through a crowd clip: a broadcast with nine people in
//! every frame, crossing each other, briefly hidden, listed in a new order in
//! every frame, with a false detection or two, as OpenPose writes it (no ids).

use formats::keypoints::Person;
use formats::track::{TrackParams, track};
use nalgebra::{Point2, Vector2};
use skeleton::{Joint, Keypoint, NUM_JOINTS, Pose2};

const FRAMES: usize = 300;
const PEOPLE: usize = 9;

/// A small deterministic generator (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A walking stick figure: the Waist at `at`, the torso `size` pixels, the
/// legs and arms swinging with `phase`. Every keypoint's confidence carries
/// `who`, so the test can tell whose detection a track holds.
fn figure(at: Point2<f64>, size: f64, phase: f64, who: usize, rng: &mut Rng) -> Pose2 {
    use Joint::*;
    let s = phase.sin();
    let offsets: [(Joint, f64, f64); NUM_JOINTS] = [
        (Waist, 0.0, 0.0),
        (Neck, 0.0, -1.0),
        (Head, 0.05, -1.35),
        (LeftShoulder, 0.35, -0.95),
        (LeftElbow, 0.4 + 0.1 * s, -0.5),
        (LeftWrist, 0.4 + 0.25 * s, -0.05),
        (RightShoulder, -0.35, -0.95),
        (RightElbow, -0.4 - 0.1 * s, -0.5),
        (RightWrist, -0.4 - 0.25 * s, -0.05),
        (LeftHip, 0.2, 0.05),
        (LeftKnee, 0.2 + 0.25 * s, 0.9),
        (LeftAnkle, 0.2 + 0.45 * s, 1.8),
        (RightHip, -0.2, 0.05),
        (RightKnee, -0.2 - 0.25 * s, 0.9),
        (RightAnkle, -0.2 - 0.45 * s, 1.8),
    ];
    let mut pose = Pose2::default();
    for (j, dx, dy) in offsets {
        let jitter = Vector2::new(rng.next() - 0.5, rng.next() - 0.5) * 3.0;
        let px = at + Vector2::new(dx, dy) * size + jitter;
        pose.joints[j.index()] = Keypoint::new(px, 0.5 + who as f64 / 100.0);
    }
    pose
}

fn who(pose: &Pose2) -> Option<usize> {
    let c = pose.joints.iter().flatten().next()?.confidence();
    Some(((c - 0.5) * 100.0).round() as usize)
}

/// Nine people on three rows of a 1920 x 1080 broadcast; on each row people
/// walk towards each other and cross. Returns per frame the detections, and
/// per person the frames in which it is visible.
fn crowd() -> (Vec<Vec<Person>>, Vec<Vec<bool>>) {
    let mut rng = Rng(2022);
    let mut frames = vec![Vec::new(); FRAMES];
    let mut visible = vec![vec![false; FRAMES]; PEOPLE];
    for (t, frame) in frames.iter_mut().enumerate() {
        for (p, seen) in visible.iter_mut().enumerate() {
            let row = p / 3;
            let size = 50.0 + 30.0 * row as f64;
            let y = 300.0 + 280.0 * row as f64;
            // Alternate directions: 0 and 2 go right, 1 goes left, crossing.
            let (x0, vx) = match p % 3 {
                0 => (200.0, 4.0),
                1 => (1700.0, -4.5),
                _ => (700.0 + 60.0 * row as f64, 1.5),
            };
            let x = x0 + vx * t as f64;
            // Hidden for 6 frames behind the person crossing it (person 1 of
            // each row, when it meets person 0), and out of frame past the edge.
            let meet = (1700.0 - 200.0) / 8.5;
            let hidden = p % 3 == 1 && (t as f64 - meet).abs() < 3.0;
            if hidden || !(0.0..1920.0).contains(&x) {
                continue;
            }
            seen[t] = true;
            let pose = figure(Point2::new(x, y), size, 0.25 * t as f64 + p as f64, p, &mut rng);
            frame.push(Person { pose, track: None, score: 0.8 });
        }
        // A false detection for three frames, and the order scrambled.
        if (100..103).contains(&t) {
            let pose = figure(Point2::new(1500.0, 950.0), 40.0, 0.0, 99, &mut rng);
            frame.push(Person { pose, track: None, score: 0.3 });
        }
        let n = frame.len();
        for i in (1..n).rev() {
            let j = (rng.next() * (i + 1) as f64) as usize;
            frame.swap(i, j.min(i));
        }
    }
    (frames, visible)
}

#[test]
fn every_person_of_a_crowd_is_one_long_track() {
    let (people, visible) = crowd();
    let tracks = track(&people, &TrackParams::default());
    let long: Vec<_> = tracks.iter().filter(|t| t.seen >= 50).collect();
    assert_eq!(long.len(), PEOPLE, "{:?}", tracks.iter().map(|t| t.seen).collect::<Vec<_>>());
    let mut claimed = [false; PEOPLE];
    for t in &long {
        // One person per track, in every frame it holds.
        let whose: Vec<usize> = t.frames.iter().filter_map(who).collect();
        let p = whose[0];
        assert!(whose.iter().all(|&w| w == p), "track {} mixes people: {whose:?}", t.id);
        assert!(!claimed[p], "person {p} is split over tracks");
        claimed[p] = true;
        // The whole of the person's visible frames.
        let shown = visible[p].iter().filter(|v| **v).count();
        assert_eq!(t.seen, shown, "person {p}: {} of {shown} frames", t.seen);
        // Bridged: one track from the first sighting to the last.
        for (f, pose) in t.frames.iter().enumerate() {
            assert_eq!(pose.detected() > 0, visible[p][f], "person {p}, frame {f}");
        }
    }
    // The false detection is a short track of its own.
    assert!(tracks.iter().any(|t| t.seen == 3 && t.frames.iter().filter_map(who).all(|w| w == 99)));
    assert!(tracks.len() <= PEOPLE + 1);
}

#[test]
fn file_track_ids_are_followed_as_given() {
    let (mut people, _) = crowd();
    for frame in &mut people {
        for d in frame.iter_mut() {
            d.track = Some(100 + who(&d.pose).unwrap() as i64);
        }
    }
    let tracks = track(&people, &TrackParams::default());
    assert_eq!(tracks.len(), PEOPLE + 1);
    for t in &tracks {
        assert!(t.frames.iter().filter_map(who).all(|w| 100 + w as i64 == t.id));
    }
}

#[test]
fn an_empty_clip_has_no_tracks_and_one_person_has_one() {
    assert!(track(&[Vec::new(), Vec::new()], &TrackParams::default()).is_empty());
    let mut rng = Rng(1);
    let people: Vec<Vec<Person>> = (0..40)
        .map(|t| {
            // Unseen for 10 frames in the middle: bridged.
            if (15..25).contains(&t) {
                return Vec::new();
            }
            let pose = figure(
                Point2::new(500.0 + 2.0 * t as f64, 500.0),
                80.0,
                0.2 * t as f64,
                0,
                &mut rng,
            );
            vec![Person { pose, track: None, score: 1.0 }]
        })
        .collect();
    let tracks = track(&people, &TrackParams::default());
    assert_eq!(tracks.len(), 1);
    assert_eq!((tracks[0].id, tracks[0].seen), (0, 30));
    // A gap longer than max_gap ends the track.
    let short = TrackParams { max_gap: 5, ..TrackParams::default() };
    assert_eq!(track(&people, &short).len(), 2);
}
