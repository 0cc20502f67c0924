//! The joint and bone tables of the 15-joint model.

use nalgebra::Point3;
use skeleton::{Bone, Error, Joint, NUM_BONES, NUM_JOINTS, bone_lengths, proportions};

#[test]
fn joints_are_numbered_as_in_the_paper() {
    let names: Vec<&str> = Joint::ALL.iter().map(|j| j.name()).collect();
    assert_eq!(
        names,
        [
            "Waist",
            "Neck",
            "Head",
            "LeftShoulder",
            "LeftElbow",
            "LeftWrist",
            "RightShoulder",
            "RightElbow",
            "RightWrist",
            "LeftHip",
            "LeftKnee",
            "LeftAnkle",
            "RightHip",
            "RightKnee",
            "RightAnkle"
        ]
    );
    for (i, j) in Joint::ALL.iter().enumerate() {
        assert_eq!(j.index(), i);
        assert_eq!(Joint::from_index(i), Some(*j));
    }
    assert_eq!(Joint::from_index(NUM_JOINTS), None);
}

#[test]
fn the_tree_is_rooted_at_the_waist_and_parents_precede_children() {
    assert_eq!(Joint::Waist.parent(), None);
    for j in &Joint::ALL[1..] {
        let p = j.parent().unwrap();
        assert!(p.index() < j.index(), "{j:?} has parent {p:?}");
    }
    use Joint::*;
    let expected = [
        (Neck, Waist),
        (Head, Neck),
        (LeftShoulder, Neck),
        (LeftElbow, LeftShoulder),
        (LeftWrist, LeftElbow),
        (RightShoulder, Neck),
        (RightElbow, RightShoulder),
        (RightWrist, RightElbow),
        (LeftHip, Waist),
        (LeftKnee, LeftHip),
        (LeftAnkle, LeftKnee),
        (RightHip, Waist),
        (RightKnee, RightHip),
        (RightAnkle, RightKnee),
    ];
    for (child, parent) in expected {
        assert_eq!(child.parent(), Some(parent));
    }
}

#[test]
fn bones_start_with_the_spine() {
    assert_eq!(Bone::all().len(), NUM_BONES);
    assert_eq!((Bone::SPINE.parent(), Bone::SPINE.child()), (Joint::Waist, Joint::Neck));
    assert_eq!(Bone::SPINE.name(), "Spine");
    for b in Bone::all() {
        assert_eq!(b.child().bone(), Some(b));
        assert_eq!(b.child().parent(), Some(b.parent()));
    }
    assert_eq!(Joint::Waist.bone(), None);
}

#[test]
fn mirroring_swaps_left_and_right() {
    for j in Joint::ALL {
        assert_eq!(j.mirror().mirror(), j);
        let (name, mirrored) = (j.name(), j.mirror().name());
        if let Some(rest) = name.strip_prefix("Left") {
            assert_eq!(mirrored, format!("Right{rest}"));
        } else if let Some(rest) = name.strip_prefix("Right") {
            assert_eq!(mirrored, format!("Left{rest}"));
        } else {
            assert_eq!(j.mirror(), j);
        }
    }
    for b in Bone::all() {
        assert_eq!(b.mirror().child(), b.child().mirror());
    }
}

#[test]
fn bone_lengths_and_proportions() {
    // A T-pose on the unit grid.
    let mut p = [Point3::origin(); NUM_JOINTS];
    let set = |p: &mut [Point3<f64>; NUM_JOINTS], j: Joint, x: f64, y: f64| {
        p[j.index()] = Point3::new(x, y, 0.0)
    };
    set(&mut p, Joint::Neck, 0.0, -0.5);
    set(&mut p, Joint::Head, 0.0, -0.75);
    set(&mut p, Joint::LeftShoulder, 0.2, -0.5);
    set(&mut p, Joint::LeftElbow, 0.5, -0.5);
    set(&mut p, Joint::LeftWrist, 0.75, -0.5);
    set(&mut p, Joint::RightShoulder, -0.2, -0.5);
    set(&mut p, Joint::RightElbow, -0.5, -0.5);
    set(&mut p, Joint::RightWrist, -0.75, -0.5);
    set(&mut p, Joint::LeftHip, 0.1, 0.0);
    set(&mut p, Joint::LeftKnee, 0.1, 0.45);
    set(&mut p, Joint::LeftAnkle, 0.1, 0.9);
    set(&mut p, Joint::RightHip, -0.1, 0.0);
    set(&mut p, Joint::RightKnee, -0.1, 0.45);
    set(&mut p, Joint::RightAnkle, -0.1, 0.9);
    let l = bone_lengths(&p);
    let expected = [0.5, 0.25, 0.2, 0.3, 0.25, 0.2, 0.3, 0.25, 0.1, 0.45, 0.45, 0.1, 0.45, 0.45];
    for (a, b) in l.iter().zip(expected) {
        assert!((a - b).abs() < 1e-12, "{l:?}");
    }
    let s = proportions(&l).unwrap();
    assert_eq!(s[0], 1.0);
    assert!((s[9] - 0.9).abs() < 1e-12);
    let mut degenerate = l;
    degenerate[0] = 0.0;
    assert!(matches!(proportions(&degenerate), Err(Error::DegenerateSpine(_))));
}
