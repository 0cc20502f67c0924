//! Step 1 beyond the paper: the proportion prior.

use pipeline::{Params, recover_proportions, synthetic};
use proptest::prelude::*;
use skeleton::{NUM_BONES, Pose2};

use crate::{camera, project};

proptest! {
    #[test]
    fn the_prior_only_raises_a_one_view_estimate(
        prior in prop::array::uniform14(0.05f64..1.5),
    ) {
        let frames: Vec<Pose2> =
            synthetic::motion(300, 5.0).iter().map(|p| project(&camera(), p)).collect();
        let free = Params { proportion_bounds: false, ..Params::default() };
        let with = Params { proportion_prior: Some(prior), ..free.clone() };
        let a = recover_proportions(&[[frames.as_slice()]], &free).unwrap();
        let b = recover_proportions(&[[frames.as_slice()]], &with).unwrap();
        for i in 0..NUM_BONES {
            prop_assert_eq!(b[i], a[i].max(prior[i]));
        }
        // With two views of the action some view sees each bone side-on: no prior.
        let two = [[frames.as_slice(), &frames[100..]]];
        prop_assert_eq!(
            recover_proportions(&two, &with).unwrap(),
            recover_proportions(&two, &free).unwrap()
        );
    }
}

#[test]
fn a_prior_rescues_legs_that_one_view_foreshortens() {
    // The walk seen with both thighs foreshortened to 60 % of their 2D length
    // in every frame (a clip that never shows them side-on): Step 1 alone makes
    // them short; with the true proportions as the prior they are right again.
    let truth = skeleton::proportions(&synthetic::LENGTHS_M).unwrap();
    let mut frames: Vec<Pose2> =
        synthetic::motion(400, 5.0).iter().map(|p| project(&camera(), p)).collect();
    for f in &mut frames {
        use skeleton::Joint::*;
        for (hip, knee) in [(LeftHip, LeftKnee), (RightHip, RightKnee)] {
            if let (Some(h), Some(k)) = (f.get(hip), f.get(knee)) {
                let px = h.pixel() + 0.6 * (k.pixel() - h.pixel());
                f.joints[knee.index()] = Some(skeleton::Keypoint::new(px, 1.0).unwrap());
            }
        }
    }
    let thigh = skeleton::Joint::LeftKnee.index() - 1;
    let free = Params { proportion_bounds: false, ..Params::default() };
    let alone = recover_proportions(&[[frames.as_slice()]], &free).unwrap();
    let with = Params { proportion_prior: Some(truth), ..free };
    let helped = recover_proportions(&[[frames.as_slice()]], &with).unwrap();
    assert!(alone[thigh] < 0.7 * truth[thigh], "{} vs {}", alone[thigh], truth[thigh]);
    assert!((helped[thigh] - truth[thigh]).abs() < 0.05 * truth[thigh], "{helped:?}");
}

#[test]
fn a_bad_prior_is_refused_by_name_and_a_good_one_round_trips() {
    let mut prior = [0.5; NUM_BONES];
    prior[3] = f64::NAN;
    let p = Params { proportion_prior: Some(prior), ..Params::default() };
    assert!(p.validate().unwrap_err().to_string().contains("proportion_prior"));
    prior[3] = -0.1;
    let p = Params { proportion_prior: Some(prior), ..Params::default() };
    assert!(p.validate().is_err());
    let p = Params { proportion_prior: Some([0.5; NUM_BONES]), ..Params::default() };
    assert_eq!(Params::from_ron(&p.to_ron().unwrap()).unwrap(), p);
    // The paper's algorithm has none.
    assert_eq!(
        Params { proportion_prior: Some([0.5; NUM_BONES]), ..Params::default() }
            .without_extensions()
            .proportion_prior,
        None
    );
}
