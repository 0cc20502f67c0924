//! Malformed dataset files are errors that name the file.

use std::path::PathBuf;

use eval::Error;
use eval::h36m::Dataset;

/// A fresh directory under the system temp dir.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("g2opose-eval-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const CAMERAS: &str = r#"{"intrinsics": [{"id": "c1", "res_w": 100, "res_h": 80, "focal_length": [50, 50],
  "center": [50, 40], "radial_distortion": [0, 0, 0], "tangential_distortion": [0, 0]}],
  "extrinsics": {"S0": [{"camera_id": "c1", "R": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "center_mm": [0, 0, -3000]}]}}"#;

#[test]
fn a_missing_index_names_the_file() {
    let dir = temp_dir("missing");
    let err = Dataset::open(&dir).unwrap_err();
    assert!(matches!(err, Error::Io { .. }));
    assert!(err.to_string().contains("index.json"), "{err}");
}

#[test]
fn malformed_json_names_the_file() {
    let dir = temp_dir("malformed");
    std::fs::write(dir.join("index.json"), "{\"sequences\": [").unwrap();
    std::fs::write(dir.join("cameras.json"), CAMERAS).unwrap();
    let err = Dataset::open(&dir).unwrap_err();
    assert!(matches!(err, Error::Json { .. }) && err.to_string().contains("index.json"), "{err}");
}

#[test]
fn a_small_dataset_of_another_subject_loads() {
    // Nothing may assume S1-S8: a subject called S0 with one camera works.
    let dir = temp_dir("tiny");
    std::fs::write(
        dir.join("index.json"),
        r#"{"sequences": [{"file": "S0_Walk_1.json", "subject": "S0", "action": "Walk", "subaction": 1, "fps": 10, "num_frames": 2}]}"#,
    )
    .unwrap();
    std::fs::write(dir.join("cameras.json"), CAMERAS).unwrap();
    let row: Vec<String> = (0..51).map(|i| format!("{}", i * 10)).collect();
    let row = format!("[{}]", row.join(","));
    std::fs::write(dir.join("S0_Walk_1.json"), format!(r#"{{"positions_mm": [{row}, {row}]}}"#))
        .unwrap();
    let data = Dataset::open(&dir).unwrap();
    assert_eq!(data.subjects(), ["S0"]);
    let cams = data.cameras("S0").unwrap();
    assert_eq!(cams.len(), 1);
    let seq = data.load_sequence(&data.sequences[0]).unwrap();
    assert_eq!(seq.frames_mm.len(), 2);
    assert_eq!(seq.frames_mm[0][1], nalgebra::Point3::new(30.0, 40.0, 50.0));
    assert!(data.cameras("S9").is_err());

    // A short row is an error naming the file and the row.
    std::fs::write(
        dir.join("S0_Walk_1.json"),
        format!(r#"{{"positions_mm": [{row}, [1, 2, 3]]}}"#),
    )
    .unwrap();
    let err = data.load_sequence(&data.sequences[0]).unwrap_err();
    let text = err.to_string();
    assert!(text.contains("S0_Walk_1.json") && text.contains("row 1"), "{text}");
}

#[test]
fn an_invalid_camera_is_an_error() {
    let dir = temp_dir("badcam");
    std::fs::write(dir.join("index.json"), r#"{"sequences": []}"#).unwrap();
    std::fs::write(dir.join("cameras.json"), CAMERAS.replace("[50, 50]", "[0, 50]")).unwrap();
    let data = Dataset::open(&dir).unwrap();
    let err = data.cameras("S0").unwrap_err();
    assert!(err.to_string().contains("focal length"), "{err}");
}
