//! The cameras, the 3D joints and the real detections of ../shared/data/h36m
//! agree, through the `camera` and `skeleton` crates.

use camera::Camera;
use eval::h36m::Dataset;
use nalgebra::Point2;
use skeleton::{HeadPoint, Joint, Layout, RawKeypoint};

/// The 3D joint that each of the 16 detector joints is paired with (the
/// detection files' `h36m17_index`).
const SH_TO_H36M17: [usize; 16] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 10, 11, 12, 13, 14, 15, 16];
/// SH_Spine and SH_HeadTop are defined differently from their 3D partners.
const SH_DIFFERENT: [usize; 2] = [7, 9];

#[test]
fn s1_directions_projects_onto_the_real_detections() {
    let Some(dir) = crate::h36m_dir() else { return };
    let data = Dataset::open(&dir).unwrap();
    let entry = data
        .sequences
        .iter()
        .find(|s| s.subject == "S1" && s.action == "Directions" && s.subaction == 1)
        .expect("index.json lists S1 Directions 1");
    let sequence = data.load_sequence(entry).unwrap();
    assert_eq!(sequence.frames_mm.len(), entry.num_frames);
    let cameras = data.cameras("S1").unwrap();
    assert_eq!(cameras.len(), 4);
    for cam in &cameras {
        let detections =
            data.load_detections(data.detection_entry(entry, &cam.id).unwrap()).unwrap();
        assert_eq!(detections.frames_px.len(), sequence.frames_mm.len());
        let (mut sum, mut count) = (0.0, 0usize);
        for (frame, detected) in sequence.frames_mm.iter().zip(&detections.frames_px) {
            let pixels: Vec<Point2<f64>> = frame
                .iter()
                .map(|p| {
                    let in_camera = cam.camera_from_world_mm.transform_point(p);
                    cam.camera.project(&in_camera).expect("in front of the camera")
                })
                .collect();
            for px in &pixels {
                assert!(
                    cam.camera.intrinsics().contains(px),
                    "camera {}: {px} is outside the image",
                    cam.id
                );
            }
            for (k, d) in detected.iter().enumerate() {
                if !SH_DIFFERENT.contains(&k) {
                    sum += (pixels[SH_TO_H36M17[k]] - d).norm();
                    count += 1;
                }
            }
        }
        let mean = sum / count as f64;
        eprintln!(
            "camera {}: mean distance to the detections {mean:.2} px over {count} joints",
            cam.id
        );
        // The data README measures 9.4-11.7 px per subject; 15 px is the bound.
        assert!(mean < 15.0, "camera {}: mean distance to the detections {mean:.1} px", cam.id);
    }
}

#[test]
fn both_h36m_adapters_give_the_same_model_joints() {
    // The 3D joints mapped by Layout::H36m17 and projected, against the
    // detections mapped by Layout::StackedHourglass16: the same 15 model joints,
    // so a mapping error in either adapter shows up as a large distance.
    let Some(dir) = crate::h36m_dir() else { return };
    let data = Dataset::open(&dir).unwrap();
    let entry =
        data.sequences.iter().find(|s| s.subject == "S1" && s.action == "Directions").unwrap();
    let sequence = data.load_sequence(entry).unwrap();
    let cam = &data.cameras("S1").unwrap()[0];
    let detections = data.load_detections(data.detection_entry(entry, &cam.id).unwrap()).unwrap();
    let mut per_joint = [0.0f64; 15];
    let frames = sequence.frames_mm.len().min(200);
    for (frame, detected) in sequence.frames_mm.iter().zip(&detections.frames_px).take(frames) {
        let model_3d = Layout::H36m17.to_points3(frame, HeadPoint::Top).unwrap();
        let raw: Vec<RawKeypoint> =
            detected.iter().map(|p| RawKeypoint { x: p.x, y: p.y, confidence: 1.0 }).collect();
        let model_2d = Layout::StackedHourglass16.to_pose2(&raw, HeadPoint::Top).unwrap();
        for j in Joint::ALL {
            let projected = project(&cam.camera, &cam.camera_from_world_mm, &model_3d[j.index()]);
            per_joint[j.index()] +=
                (projected - model_2d.get(j).unwrap().pixel()).norm() / frames as f64;
        }
    }
    eprintln!("per-joint mean distance, px: {per_joint:.1?}");
    for j in Joint::ALL {
        // The detector's head top sits above the H36M head joint (README: 23 px).
        let bound = if j == Joint::Head { 40.0 } else { 20.0 };
        assert!(per_joint[j.index()] < bound, "{j:?}: {:.1} px", per_joint[j.index()]);
    }
}

fn project(
    camera: &Camera,
    camera_from_world: &camera::CameraFromWorld,
    p: &nalgebra::Point3<f64>,
) -> Point2<f64> {
    camera.project(&camera_from_world.transform_point(p)).unwrap()
}
