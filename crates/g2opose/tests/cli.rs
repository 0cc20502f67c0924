//! Runs the `g2opose` binary on inputs made here, in every format, and on
//! every kind of bad input: exit codes, messages, outputs and their shapes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use camera::{Camera, Intrinsics};
use nalgebra::{Rotation3, Vector3};
use serde_json::{Value, json};
use skeleton::{HeadPoint, Joint, Layout, Pose2, Source};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_g2opose"))
}

/// A fresh directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("g2opose-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().unwrap()
}

/// The binary on `args`, its standard input, output and error piped.
fn spawn<I: IntoIterator<Item = S>, S: AsRef<std::ffi::OsStr>>(args: I) -> std::process::Child {
    bin()
        .args(args)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

/// The lines of a spawned child's standard output as they come, read on a
/// thread (join it after the child exits).
fn lines_of(
    child: &mut std::process::Child,
) -> (std::sync::mpsc::Receiver<String>, std::thread::JoinHandle<()>) {
    use std::io::{BufRead, BufReader};
    let (tx, rx) = std::sync::mpsc::channel();
    let stdout = child.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        for l in BufReader::new(stdout).lines() {
            if tx.send(l.unwrap()).is_err() {
                break;
            }
        }
    });
    (rx, reader)
}

/// The binary on `args` with `input` on its standard input, written from a
/// thread (the child writes while it reads).
fn run_with_stdin(args: &[&str], input: &str) -> Output {
    use std::io::Write;
    let mut child = spawn(args);
    let mut stdin = child.stdin.take().unwrap();
    let text = input.to_owned();
    let writer = std::thread::spawn(move || stdin.write_all(text.as_bytes()).unwrap());
    let o = child.wait_with_output().unwrap();
    writer.join().unwrap();
    o
}

/// Each frame of a `g2opose-keypoints-v1` file as one JSON Lines record.
fn jsonl_lines(keypoints_file: &Value) -> String {
    keypoints_file["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            json!({"format": "g2opose-keypoints-v1", "layout": "g2opose15", "keypoints": f})
                .to_string()
                + "\n"
        })
        .collect()
}

/// `g2opose lift -i - -c camera --to jsonl` and `extra` on `input`, which
/// must succeed: its lines and its stderr.
fn stream_lines(camera: &Path, extra: &[&str], input: &str) -> (Vec<Value>, String) {
    let mut args = vec!["lift", "-i", "-", "-c", camera.to_str().unwrap(), "--to", "jsonl"];
    args.extend(extra);
    let o = run_with_stdin(&args, input);
    assert!(o.status.success(), "{}", stderr(&o));
    let lines = String::from_utf8(o.stdout.clone())
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (lines, stderr(&o))
}

/// `g2opose lift -i input -c camera` and `extra`.
fn lift_with(input: &Path, camera: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["lift", "-i", input.to_str().unwrap(), "-c", camera.to_str().unwrap()];
    args.extend_from_slice(extra);
    run(&args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn camera() -> Camera {
    Camera::pinhole(Intrinsics::new(1145.0, 1144.0, 512.0, 515.0, 1000, 1000).unwrap())
}

const CAMERA_RON: &str =
    "(fx: 1145.0, fy: 1144.0, cx: 512.0, cy: 515.0, width: 1000, height: 1000)";

/// The synthetic motion as 2D model poses.
fn poses(frames: usize) -> Vec<Pose2> {
    pipeline::synthetic::motion(frames, 4.5)
        .iter()
        .map(|p| pipeline::observe(&camera(), &p.positions_m))
        .collect()
}

/// Keypoints of `layout` that give back `pose`'s joints: each joint is written
/// to the first plain keypoint of its source list; the rest are missing.
fn keypoints(layout: Layout, pose: &Pose2) -> Vec<[f64; 3]> {
    let mut out = vec![[0.0; 3]; layout.keypoint_count()];
    for joint in Joint::ALL {
        let Some(k) = pose.get(joint) else { continue };
        for s in layout.sources(joint, HeadPoint::Face) {
            if let Source::Keypoint(i) = *s {
                if out[i][2] == 0.0 {
                    out[i] = [k.pixel().x, k.pixel().y, 0.9];
                }
                break;
            }
        }
    }
    out
}

fn flat(k: &[[f64; 3]]) -> Vec<f64> {
    k.iter().flatten().copied().collect()
}

fn write(path: &Path, v: &Value) {
    std::fs::write(path, serde_json::to_string(v).unwrap()).unwrap();
}

/// The one person of a lifted file of one person.
fn one(v: &Value) -> &Value {
    let people = v["people"].as_array().expect("a lifted file has people");
    assert_eq!(people.len(), 1, "expected one person");
    &people[0]
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The checks every lifted JSON must pass: 15 named joints in model order,
/// metres, in front of the camera, one entry per input frame.
fn check_lifted(v: &Value, frames: usize) {
    assert_eq!(v["format"], "g2opose-lifted-v2");
    assert_eq!(v["units"], "m");
    let names: Vec<&str> =
        v["joints"].as_array().unwrap().iter().map(|n| n.as_str().unwrap()).collect();
    let expected: Vec<&str> = Joint::ALL.iter().map(|j| j.name()).collect();
    assert_eq!(names, expected);
    let f = one(v)["frames"].as_array().unwrap();
    assert_eq!(f.len(), frames);
    let mut posed = 0;
    for frame in f {
        if let Some(joints) = frame["joints_m"].as_array() {
            posed += 1;
            assert_eq!(joints.len(), 15);
            for p in joints {
                let p: Vec<f64> =
                    p.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
                assert!(p.iter().all(|x| x.is_finite()));
                assert!(p[2] > 1.0 && p[2] < 20.0, "depth {} m", p[2]);
            }
        }
        assert_eq!(frame["keypoints_px"].as_array().unwrap().len(), 15);
    }
    assert!(posed > frames / 2, "{posed} of {frames} frames have a pose");
}

fn joints_of(v: &Value, frame: usize) -> Vec<f64> {
    person_joints(one(v), frame)
}

/// One person's joints in one frame, flat.
fn person_joints(person: &Value, frame: usize) -> Vec<f64> {
    person["frames"][frame]["joints_m"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|p| p.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
        .collect()
}

#[test]
fn demo_reproduces_its_golden_numbers_and_draws() {
    let dir = scratch("demo");
    let picture = dir.join("demo.svg");
    let o = run(&["demo", "--output", picture.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    let mpjpe: f64 = out
        .lines()
        .find_map(|l| l.trim().strip_prefix("MPJPE (Eq. 37, root-aligned): "))
        .and_then(|l| l.strip_suffix(" mm"))
        .unwrap()
        .parse()
        .unwrap();
    // Golden value: 62.6 mm on 600 frames (docs/cli.md). The tolerance allows
    // for floating-point differences between machines, not for a regression.
    assert!((mpjpe - 62.6).abs() < 2.0, "demo MPJPE {mpjpe} mm");
    assert!(out.contains("600 frames"), "{out}");
    let svg = std::fs::read_to_string(&picture).unwrap();
    assert!(svg.starts_with("<svg") && svg.matches("<line").count() > 30, "{svg}");
    // A reader that goes away (`g2opose demo | head -1`) is no error, and the
    // picture is still drawn.
    std::fs::remove_file(&picture).unwrap();
    let mut child = bin()
        .args(["demo", "--output", picture.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success() && o.stderr.is_empty(), "{}", stderr(&o));
    assert!(picture.exists());
}

#[test]
fn openpose_directory_lifts_to_json_csv_and_bvh() {
    let dir = scratch("openpose");
    let input = dir.join("openpose");
    std::fs::create_dir_all(&input).unwrap();
    let frames = poses(60);
    for (i, p) in frames.iter().enumerate() {
        let people = if i == 7 {
            json!([]) // nobody: a gap
        } else {
            json!([{"person_id": [-1], "pose_keypoints_2d": flat(&keypoints(Layout::OpenPoseBody25, p))}])
        };
        write(
            &input.join(format!("clip_{i:012}_keypoints.json")),
            &json!({"version": 1.3, "people": people}),
        );
    }
    let camera = dir.join("camera.ron");
    std::fs::write(&camera, CAMERA_RON).unwrap();
    let json_out = dir.join("poses.json");
    let o = run(&[
        "lift",
        "--input",
        input.to_str().unwrap(),
        "--camera",
        camera.to_str().unwrap(),
        "--output",
        json_out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("guessed openpose"), "{}", stderr(&o));
    let v = read_json(&json_out);
    check_lifted(&v, 60);
    assert_eq!(v["input"]["layout"], "OpenPose BODY_25");
    assert_eq!(one(&v)["frames"][7]["gap"], true);
    assert!(one(&v)["frames"][7]["joints_m"].is_null());
    assert_eq!(one(&v)["frames"][3]["name"], "clip_000000000003_keypoints.json");

    // CSV: a header and one row per frame and joint, in model order.
    let csv_out = dir.join("poses.csv");
    let o = run(&[
        "lift",
        "-i",
        input.to_str().unwrap(),
        "-c",
        camera.to_str().unwrap(),
        "-o",
        csv_out.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).is_empty(), "--quiet printed {}", stderr(&o));
    let csv = std::fs::read_to_string(&csv_out).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "person,frame,name,joint,x_m,y_m,z_m,u_px,v_px,confidence,gap");
    assert_eq!(lines.len(), 1 + 60 * 15);
    assert!(lines[1].starts_with("0,0,clip_000000000000_keypoints.json,Waist,"));
    assert!(lines[15].starts_with("0,0,clip_000000000000_keypoints.json,RightAnkle,"));
    // Each row names its frame's file, as the JSON does.
    let row: Vec<&str> = lines[1 + 15 * 3].split(',').collect();
    assert_eq!(row[..4], ["0", "3", "clip_000000000003_keypoints.json", "Waist"]);
    // The CSV holds the JSON's numbers.
    let row: Vec<&str> = lines[1 + 15 * 5 + 4].split(',').collect();
    let j = joints_of(&v, 5);
    for (k, x) in row[4..7].iter().enumerate() {
        assert!((x.parse::<f64>().unwrap() - j[3 * 4 + k]).abs() < 1e-5);
    }

    // BVH: parsed by an independent reader; its forward kinematics gives back
    // the lifted joints.
    let bvh_out = dir.join("poses.bvh");
    let o = run(&[
        "lift",
        "-i",
        input.to_str().unwrap(),
        "-c",
        camera.to_str().unwrap(),
        "-o",
        bvh_out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let worst =
        bvh_round_trip(&std::fs::read(&bvh_out).unwrap(), &v, &|w| Vector3::new(w.x, -w.y, -w.z));
    // Stated tolerance (docs/cli.md), 0.1 mm: the BVH skeleton has one length
    // per bone, the lifter outputs every bone at exactly that length
    // (`exact_bone_lengths`), and the rotations are exact (unit test); what is
    // left is the file's six decimals. 1.6 mm before exact lengths.
    assert!(worst < 1e-4, "BVH round trip off by {worst} m");
}

/// Forward kinematics of a parsed BVH, compared with a lifted JSON: the
/// largest joint position error over the frames with a pose, metres.
/// The largest distance between the joints of a BVH file, parsed by an
/// independent reader and posed by its channels, and the lifted JSON's, each
/// world point taken back to the camera frame by `to_camera`.
fn bvh_round_trip(
    bytes: &[u8],
    lifted: &Value,
    to_camera: &dyn Fn(Vector3<f64>) -> Vector3<f64>,
) -> f64 {
    use bvh_anim::ChannelType as C;
    let bvh = bvh_anim::from_bytes(bytes).unwrap();
    let joints: Vec<_> = bvh.joints().map(|j| j.data().clone()).collect();
    assert_eq!(joints.len(), 21);
    let frames: Vec<Vec<f32>> = bvh.frames().map(|f| f.as_slice().to_vec()).collect();
    let lifted_frames = one(lifted)["frames"].as_array().unwrap();
    assert_eq!(frames.len(), lifted_frames.len());
    let names: Vec<String> = lifted["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap().to_string())
        .collect();
    let mut worst = 0.0f64;
    for (f, values) in frames.iter().enumerate() {
        if lifted_frames[f]["joints_m"].is_null() {
            continue;
        }
        let truth = joints_of(lifted, f);
        let mut global: Vec<(Rotation3<f64>, Vector3<f64>)> = Vec::new();
        for j in &joints {
            let mut r = Rotation3::identity();
            let mut t = Vector3::zeros();
            for c in j.channels() {
                let x = f64::from(values[c.motion_index()]);
                match c.channel_type() {
                    C::PositionX => t.x = x,
                    C::PositionY => t.y = x,
                    C::PositionZ => t.z = x,
                    C::RotationX => {
                        r *= Rotation3::from_axis_angle(&Vector3::x_axis(), x.to_radians())
                    }
                    C::RotationY => {
                        r *= Rotation3::from_axis_angle(&Vector3::y_axis(), x.to_radians())
                    }
                    C::RotationZ => {
                        r *= Rotation3::from_axis_angle(&Vector3::z_axis(), x.to_radians())
                    }
                }
            }
            let o = j.offset();
            let offset = Vector3::new(f64::from(o.x), f64::from(o.y), f64::from(o.z));
            let g = match j.parent_index() {
                None => (r, t + offset),
                Some(p) => (global[p].0 * r, global[p].1 + global[p].0 * offset),
            };
            global.push(g);
            let name = j.name().to_string();
            if let Some(k) = names.iter().position(|n| *n == name) {
                let p = to_camera(g.1);
                let e = (p - Vector3::new(truth[3 * k], truth[3 * k + 1], truth[3 * k + 2])).norm();
                worst = worst.max(e);
            }
        }
    }
    worst
}

#[test]
fn coco_results_take_the_best_person_or_follow_a_track() {
    let dir = scratch("coco");
    let frames = poses(40);
    let mut single = Vec::new();
    let mut crowded = Vec::new();
    let mut tracked = Vec::new();
    for (i, p) in frames.iter().enumerate() {
        let k = flat(&keypoints(Layout::Coco17, p));
        // A bystander: the same pose shifted, with a lower score.
        let other: Vec<f64> = k.chunks(3).flat_map(|c| [c[0] + 300.0, c[1] + 20.0, c[2]]).collect();
        single.push(json!({"image_id": i, "category_id": 1, "keypoints": k, "score": 0.9}));
        crowded.push(json!({"image_id": i, "category_id": 1, "keypoints": other, "score": 0.5}));
        crowded.push(json!({"image_id": i, "category_id": 1, "keypoints": k, "score": 0.9}));
        // Tracked: the person of interest (track 3) scores lower than the
        // bystander (track 8), who is seen in fewer images.
        tracked.push(json!({"image_id": i, "keypoints": k, "score": 0.4, "track_id": 3}));
        if i % 2 == 0 {
            tracked.push(json!({"image_id": i, "keypoints": other, "score": 0.95, "track_id": 8}));
        }
    }
    // Image ids out of order must come back in order.
    crowded.reverse();
    let lift = |name: &str, doc: Value, extra: &[&str]| {
        let input = dir.join(format!("{name}.json"));
        write(&input, &doc);
        let out = dir.join(format!("{name}-out.json"));
        let mut args = vec!["lift", "-i", input.to_str().unwrap(), "--image-size", "1000x1000"];
        args.extend(["-o", out.to_str().unwrap()]);
        args.extend(extra);
        let o = run(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        (read_json(&out), stderr(&o))
    };
    let (a, log) = lift("single", Value::Array(single), &[]);
    check_lifted(&a, 40);
    assert!(log.contains("guessed coco"), "{log}");
    assert!(log.contains("warning: no --camera"), "{log}");
    // Both people of the crowded file, each tracked through every image; the
    // person of interest is lifted as when alone.
    let (b, log) = lift("crowded", Value::Array(crowded.clone()), &[]);
    assert!(log.contains("40 image(s) show several people"), "{log}");
    assert!(
        log.contains("2 track(s) of people; lifting 2 (0 in 40 frames, 1 in 40 frames)"),
        "{log}"
    );
    let people = b["people"].as_array().unwrap();
    assert_eq!(people.len(), 2);
    let alone = |p: &Value| [0, 17, 39].iter().all(|&f| person_joints(p, f) == joints_of(&a, f));
    assert_eq!(people.iter().filter(|p| alone(p)).count(), 1);
    // --person picks one: by id, or the largest (here the one of interest,
    // whose torso is the same size: the first of equals).
    let (only, _) = lift("crowded-one", Value::Array(crowded), &["--person", "1"]);
    assert_eq!(only["people"][0]["id"], 1);
    assert_eq!(only["people"].as_array().unwrap().len(), 1);
    // The file's track ids are followed: track 3 in every image, track 8 in half.
    let (c, log) = lift("tracked", Value::Array(tracked.clone()), &[]);
    assert!(log.contains("lifting 2 (3 in 40 frames, 8 in 20 frames)"), "{log}");
    let three = c["people"].as_array().unwrap().iter().find(|p| p["id"] == 3).unwrap();
    for f in [0, 17, 39] {
        assert_eq!(person_joints(three, f), joints_of(&a, f), "frame {f}");
    }
    let eight = c["people"].as_array().unwrap().iter().find(|p| p["id"] == 8).unwrap();
    assert_eq!(eight["frames"][1]["gap"], true);
    assert_eq!(eight["frames"][2]["gap"], false);
    let (d, _) = lift("tracked-3", Value::Array(tracked), &["--person", "3"]);
    assert_eq!(joints_of(&d, 17), joints_of(&a, 17));
}

#[test]
fn mediapipe_own_format_h36m_and_stdin_agree() {
    let dir = scratch("formats");
    let frames = poses(30);
    let camera = dir.join("camera.json");
    std::fs::write(
        &camera,
        r#"{"fx": 1145, "fy": 1144, "cx": 512, "cy": 515, "width": 1000, "height": 1000}"#,
    )
    .unwrap();
    // MediaPipe, normalized: needs the image size.
    let mp: Vec<Value> = frames
        .iter()
        .map(|p| {
            let k = keypoints(Layout::MediaPipe33, p);
            Value::Array(
                k.iter()
                    .map(|[x, y, c]| json!({"x": x / 1000.0, "y": y / 1000.0, "z": 0.0, "visibility": c}))
                    .collect(),
            )
        })
        .collect();
    let mp_path = dir.join("mediapipe.json");
    write(&mp_path, &Value::Array(mp));
    let out = dir.join("mp.json");
    let o = run(&[
        "lift",
        "-i",
        mp_path.to_str().unwrap(),
        "-c",
        camera.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--image-size"), "{}", stderr(&o));
    assert!(!out.exists());
    let o = run(&[
        "lift",
        "-i",
        mp_path.to_str().unwrap(),
        "-c",
        camera.to_str().unwrap(),
        "--image-size",
        "1000x1000",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mp = read_json(&out);
    check_lifted(&mp, 30);
    assert_eq!(mp["input"]["format"], "mediapipe");

    // The own format with the model's joints and an embedded camera.
    let own = json!({
        "format": "g2opose-keypoints-v1", "layout": "g2opose15", "fps": 25,
        "camera": {"fx": 1145, "fy": 1144, "cx": 512, "cy": 515, "width": 1000, "height": 1000},
        "frames": frames.iter().map(|p| {
            Value::Array(p.joints.iter().map(|k| k.map_or(json!([0, 0, 0]), |k| json!([k.pixel().x, k.pixel().y, 0.9]))).collect())
        }).collect::<Vec<_>>(),
    });
    let own_path = dir.join("own.json");
    write(&own_path, &own);
    let o = run(&["lift", "-i", own_path.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let from_file: Value = serde_json::from_slice(&o.stdout).unwrap();
    check_lifted(&from_file, 30);
    assert_eq!(from_file["fps"], 25.0);

    // The same through stdin, as CSV.
    let o = run_with_stdin(&["lift", "--input", "-", "--to", "csv"], &own.to_string());
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = String::from_utf8(o.stdout).unwrap();
    assert_eq!(csv.lines().count(), 1 + 30 * 15);
    let x: f64 = csv.lines().nth(1).unwrap().split(',').nth(4).unwrap().parse().unwrap();
    assert!((x - joints_of(&from_file, 0)[0]).abs() < 1e-5);

    // A Human3.6M detection file (16 joints, two numbers each).
    let rows: Vec<Vec<f64>> = frames
        .iter()
        .map(|p| {
            keypoints(Layout::StackedHourglass16, p).iter().flat_map(|k| [k[0], k[1]]).collect()
        })
        .collect();
    let h36m = dir.join("S0_Test_1.0.sh2d.json");
    write(
        &h36m,
        &json!({"format": "h36m-sh-detections-v1", "fps": 50.0, "image_size": [1000, 1000], "keypoints_px": rows}),
    );
    let o = run(&["lift", "-i", h36m.to_str().unwrap(), "-c", camera.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    check_lifted(&v, 30);
    assert_eq!(v["input"]["layout"], "Stacked Hourglass 16");
}

#[test]
fn real_h36m_detections_find_their_camera() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/h36m");
    let file = data.join("detections/S1_Directions_1.54138969.sh2d.json");
    if !file.exists() {
        eprintln!("skipped: {} is absent", file.display());
        return;
    }
    let dir = scratch("h36m");
    let out = dir.join("s1.json");
    let o = run(&["lift", "-i", file.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("camera 54138969 of S1"), "{}", stderr(&o));
    let v = read_json(&out);
    check_lifted(&v, 1612);
    assert!(v["camera"]["distortion"]["h36m"].is_object());
    // A whole clip: some frames take a part from the backward pass, most not all.
    let from_backward = one(&v)["frames"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f["diagnostics"]["backward"].as_array().unwrap().contains(&json!(true)))
        .count();
    assert!(from_backward > 0 && from_backward < 1612, "{from_backward} frames");
}

#[test]
fn render_draws_svg_png_and_every_kth_frame() {
    let dir = scratch("render");
    let own = json!({
        "format": "g2opose-keypoints-v1", "layout": "g2opose15", "image_size": [1000, 1000],
        "frames": poses(20).iter().map(|p| {
            Value::Array(p.joints.iter().map(|k| k.map_or(json!([0, 0, 0]), |k| json!([k.pixel().x, k.pixel().y, 0.9]))).collect())
        }).collect::<Vec<_>>(),
    });
    let input = dir.join("own.json");
    write(&input, &own);
    let lifted = dir.join("lifted.json");
    assert!(
        run(&["lift", "-i", input.to_str().unwrap(), "-o", lifted.to_str().unwrap(), "-q"])
            .status
            .success()
    );
    let svg = dir.join("one.svg");
    let o = run(&[
        "render",
        "-i",
        lifted.to_str().unwrap(),
        "--frame",
        "5",
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&svg).unwrap();
    // 14 bones in each of four skeletons (input, input again under the
    // projection, projection, side view).
    assert_eq!(text.matches("<line").count(), 14 * 4, "{text}");
    assert!(text.contains("frame 5"));
    let png = dir.join("many.png");
    let o = run(&[
        "render",
        "-i",
        lifted.to_str().unwrap(),
        "--every",
        "7",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for i in [0, 7, 14] {
        let bytes = std::fs::read(dir.join(format!("many-{i:06}.png"))).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
    }
    assert!(!dir.join("many-000021.png").exists());
    let o = run(&[
        "render",
        "-i",
        lifted.to_str().unwrap(),
        "--frame",
        "99",
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("the file has 20 frames"), "{}", stderr(&o));
    // A one-person file of earlier versions (g2opose-lifted-v1: the person's
    // fields at the top level) draws the same picture.
    let v2 = read_json(&lifted);
    let mut v1 = v2.clone();
    let map = v1.as_object_mut().unwrap();
    map.remove("people");
    map.insert("format".into(), json!("g2opose-lifted-v1"));
    for key in ["scale", "bone_lengths_m", "frames"] {
        map.insert(key.into(), one(&v2)[key].clone());
    }
    let old = dir.join("lifted-v1.json");
    write(&old, &v1);
    let svg1 = dir.join("one-v1.svg");
    let o =
        run(&["render", "-i", old.to_str().unwrap(), "--frame", "5", "-o", svg1.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&svg1).unwrap(), text);
}

/// One bad input: the exit code, a one-line message naming `needle`, and no
/// output written (an existing output is left as it was).
/// `lift -i INPUT -c CAMERA -o OUTPUT` plus `extra`, as arguments.
fn lift_args(input: &Path, camera: &Path, output: &Path, extra: &[&str]) -> Vec<String> {
    let mut args: Vec<String> = ["lift", "-i"].map(String::from).to_vec();
    args.push(input.display().to_string());
    args.extend(["-c".to_string(), camera.display().to_string(), "-o".to_string()]);
    args.push(output.display().to_string());
    args.extend(extra.iter().map(|s| s.to_string()));
    args
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

fn rejects(args: &[&str], output: &Path, needle: &str, code: i32) {
    std::fs::write(output, "previous result").unwrap();
    let o = run(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
    // Notes and warnings may come first; the error is one line, the last.
    let errors: Vec<&str> = err.lines().filter(|l| l.starts_with("g2opose: error: ")).collect();
    assert_eq!(errors.len(), 1, "{args:?}: {err:?}");
    assert!(err.trim_end().lines().last() == Some(errors[0]), "{args:?}: {err:?}");
    assert!(errors[0].contains(needle), "{args:?}: {err:?} lacks {needle:?}");
    assert!(!err.contains("panicked") && !err.contains("internal error"), "{err}");
    assert_eq!(std::fs::read_to_string(output).unwrap(), "previous result", "{args:?}");
    let leftovers: Vec<_> = std::fs::read_dir(output.parent().unwrap())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

#[test]
fn every_bad_input_gets_one_line_an_exit_code_and_no_output() {
    let dir = scratch("bad");
    let out = dir.join("out.json");
    let o = out.to_str().unwrap();
    let file = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let good_frame: Vec<Value> = poses(1)[0]
        .joints
        .iter()
        .map(|k| k.map_or(json!([0, 0, 0]), |k| json!([k.pixel().x, k.pixel().y, 0.9])))
        .collect();
    let own = |frames: Value| {
        json!({"format": "g2opose-keypoints-v1", "layout": "g2opose15", "image_size": [1000, 1000], "frames": frames}).to_string()
    };
    let missing = dir.join("nope.json");
    rejects(&["lift", "-i", missing.to_str().unwrap(), "-o", o], &out, "nope.json", 1);
    let f = file("broken.json", "{\"format\": \"g2opose-keypoints-v1\", \"frames\": [");
    rejects(&["lift", "-i", &f, "-o", o], &out, "broken.json: invalid JSON", 1);
    let f = file("binary.json", "\u{0}\u{1}garbage");
    rejects(&["lift", "-i", &f, "-o", o], &out, "binary.json", 1);
    let f = file("what.json", "{\"hello\": 1}");
    rejects(&["lift", "-i", &f, "-o", o], &out, "cannot tell the format", 1);
    let f = file("count.json", &own(json!([[[1, 2, 0.9], [3, 4, 0.9]]])));
    rejects(&["lift", "-i", &f, "-o", o], &out, "frame 0: 2 keypoints, expected 15", 1);
    let f = file(
        "coco-count.json",
        &json!([{"image_id": 1, "keypoints": [1.0, 2.0, 1.0], "score": 1.0}]).to_string(),
    );
    rejects(
        &["lift", "-i", &f, "-o", o],
        &out,
        "1 keypoints, expected 17 (COCO-17) or 26 (Halpe-26)",
        1,
    );
    let mut nan = good_frame.clone();
    nan[3] = json!(["NaN", 100.0, 0.9]);
    let f = file("nan.json", &own(json!([nan])));
    rejects(&["lift", "-i", &f, "-o", o], &out, "keypoint 3 is not [x, y, confidence]", 1);
    // JSON has no NaN; an overflowing number is the infinite case.
    let mut big = good_frame.clone();
    big[2] = json!([1e308, 100.0, 0.9]);
    let text = own(json!([big]));
    assert!(text.contains("1e+308"), "{text}");
    let f = file("huge.json", &text);
    rejects(
        &["lift", "-i", &f, "-o", o],
        &out,
        "huge.json: frame 0: keypoint 2 has a coordinate beyond 1e7 pixels",
        1,
    );
    let f = file("inf.json", &text.replace("1e+308", "1e999"));
    rejects(&["lift", "-i", &f, "-o", o], &out, "inf.json", 1);
    let f = file("empty.json", &own(json!([])));
    rejects(&["lift", "-i", &f, "-o", o], &out, "empty.json: no frames", 1);
    let f = file("nobody.json", &own(json!([null, null])));
    rejects(&["lift", "-i", &f, "-o", o], &out, "nobody.json: no frame has the 8 joints", 1);
    let good = file("good.json", &own(json!([good_frame, good_frame])));
    let cam = file("cam.ron", "(fx: -5.0, fy: 1.0, cx: 1.0, cy: 1.0, width: 10, height: 10)");
    rejects(
        &["lift", "-i", &good, "-c", &cam, "-o", o],
        &out,
        "cam.ron: camera: focal length must be positive",
        1,
    );
    let cam = file("cam0.ron", "(fx: 5.0, fy: 5.0, cx: 1.0, cy: 1.0, width: 0, height: 10)");
    rejects(
        &["lift", "-i", &good, "-c", &cam, "-o", o],
        &out,
        "cam0.ron: camera: image size must be positive",
        1,
    );
    rejects(
        &["lift", "-i", &good, "--image-size", "0x10", "-o", o],
        &out,
        "image size must be positive",
        2,
    );
    rejects(&["lift", "-i", &good, "--image-size", "0x10", "-o", o], &out, "--image-size", 2);
    let no_size = file(
        "nosize.json",
        &json!({"format": "g2opose-keypoints-v1", "layout": "g2opose15", "frames": [good_frame]})
            .to_string(),
    );
    rejects(&["lift", "-i", &no_size, "-o", o], &out, "no camera: give --camera", 2);
    let f = file("params.ron", "(supposed_depth_m: -1.0)");
    rejects(&["lift", "-i", &good, "-p", &f, "-o", o], &out, "params.ron", 1);
    rejects(
        &["lift", "-i", &good, "-o", dir.join("out.xyz").to_str().unwrap()],
        &out,
        "out.xyz: unknown output type",
        2,
    );
    let lifted_bad = file("lifted.json", "{\"format\": \"something-else\"}");
    rejects(
        &["render", "-i", &lifted_bad, "-o", o.replace(".json", ".svg").as_str()],
        &out,
        "lifted.json: not a lifted file",
        1,
    );
    // An OpenPose directory with one truncated file.
    let op = dir.join("op");
    std::fs::create_dir_all(&op).unwrap();
    std::fs::write(op.join("a_000_keypoints.json"), "{\"people\": [").unwrap();
    rejects(
        &["lift", "-i", op.to_str().unwrap(), "--image-size", "100x100", "-o", o],
        &out,
        "a_000_keypoints.json: invalid JSON",
        1,
    );
    // Unwritable output: nothing half-written.
    let o2 = dir.join("no-such-dir/out.json");
    let r = run(&["lift", "-i", &good, "-o", o2.to_str().unwrap(), "-q"]);
    assert_eq!(r.status.code(), Some(1));
    assert!(stderr(&r).contains("cannot write"), "{}", stderr(&r));
}

#[test]
fn height_sets_the_metric_scale_without_changing_the_projection() {
    let dir = scratch("height");
    let own = json!({
        "format": "g2opose-keypoints-v1", "layout": "g2opose15", "image_size": [1000, 1000],
        "frames": poses(30).iter().map(|p| {
            Value::Array(p.joints.iter().map(|k| k.map_or(json!([0, 0, 0]), |k| json!([k.pixel().x, k.pixel().y, 0.9]))).collect())
        }).collect::<Vec<_>>(),
    });
    let input = dir.join("own.json");
    write(&input, &own);
    let lift = |extra: &[&str]| {
        let mut args = vec!["lift", "-i", input.to_str().unwrap(), "-q"];
        args.extend_from_slice(extra);
        let o = run(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_slice::<Value>(&o.stdout).unwrap()
    };
    let plain = lift(&[]);
    let tall = lift(&["--height", "1.9"]);
    assert_eq!(one(&plain)["scale"]["kind"], "supposed_depth");
    assert_eq!(one(&tall)["scale"]["kind"], "height");
    let lengths = |v: &Value| -> Vec<f64> {
        one(v)["bone_lengths_m"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
    };
    let k = lengths(&tall)[0] / lengths(&plain)[0];
    for (a, b) in lengths(&plain).iter().zip(lengths(&tall)) {
        assert!((b / a - k).abs() < 1e-9, "every bone scales alike");
    }
    // Ankle to Head plus a tenth for the feet and the crown is the height
    // (pipeline::lengths_for_height).
    let l = lengths(&tall);
    let chain = l[Joint::LeftAnkle.index() - 1]
        + l[Joint::LeftKnee.index() - 1]
        + l[0]
        + l[Joint::Head.index() - 1];
    assert!((1.1 * chain - 1.9).abs() < 1e-6, "height {}", 1.1 * chain);
    // Scaled about the camera centre: every joint's ray is unchanged.
    for f in [0, 15, 29] {
        let (a, b) = (joints_of(&plain, f), joints_of(&tall, f));
        for j in 0..15 {
            let (pa, pb) = (&a[3 * j..3 * j + 3], &b[3 * j..3 * j + 3]);
            assert!((pb[2] / pa[2] - k).abs() < 1e-9);
            assert!(
                (pa[0] / pa[2] - pb[0] / pb[2]).abs() < 1e-12
                    && (pa[1] / pa[2] - pb[1] / pb[2]).abs() < 1e-12
            );
        }
    }
    let o = run(&["lift", "-i", input.to_str().unwrap(), "--height", "12"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--height 12"), "{}", stderr(&o));
}

#[test]
fn mode_paper_switches_off_the_rules_beyond_the_paper() {
    let dir = scratch("mode");
    let frames = poses(60);
    let input = dir.join("own.json");
    let own: Vec<Value> = frames
        .iter()
        .map(|p| Value::Array(keypoints(Layout::Model15, p).iter().map(|k| json!(k)).collect()))
        .collect();
    write(&input, &json!({"format": "g2opose-keypoints-v1", "layout": "g2opose15", "frames": own}));
    let camera = dir.join("camera.ron");
    std::fs::write(
        &camera,
        "(fx: 1145.0, fy: 1144.0, cx: 512.0, cy: 515.0, width: 1000, height: 1000)",
    )
    .unwrap();
    let rules = |mode: &str| {
        let out = dir.join(format!("{mode}.json"));
        let o = run(&[
            "lift",
            "--input",
            input.to_str().unwrap(),
            "--camera",
            camera.to_str().unwrap(),
            "--mode",
            mode,
            "--output",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let v = read_json(&out);
        check_lifted(&v, 60);
        let frames = one(&v)["frames"].as_array().unwrap().clone();
        let rules = frames
            .iter()
            .flat_map(|f| f["diagnostics"]["corrections"].as_array().cloned().unwrap_or_default())
            .filter(|c| ["head", "left_ankle", "right_ankle"].contains(&c.as_str().unwrap()))
            .count();
        let backward = frames
            .iter()
            .filter(|f| f["diagnostics"]["backward"].as_array().unwrap().contains(&json!(true)))
            .count();
        // How far the Waist strays from the supposed 5 m (the depth track;
        // measured 0.5 mm with --mode paper, 17 mm with the default).
        let waist_off = frames
            .iter()
            .map(|f| (f["joints_m"][0][2].as_f64().unwrap() - 5.0).abs())
            .fold(0.0, f64::max);
        (rules, backward, waist_off)
    };
    let (rules_paper, backward_paper, off_paper) = rules("paper");
    assert_eq!((rules_paper, backward_paper), (0, 0));
    let (rules_default, backward_default, off_default) = rules("default");
    // The Head and ankle rules need a pose that breaks them; the backward
    // pass and the depth track run on every clip.
    assert!(rules_default + backward_default > 0);
    assert!(off_paper < 0.005 && off_default > 0.005, "{off_paper} {off_default}");
    // --mode and --params together are a usage error.
    let o =
        run(&["lift", "--input", input.to_str().unwrap(), "--mode", "paper", "--params", "x.ron"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// An OpenPose directory as Pose2Sim writes it: BODY_25B, one file per frame.
/// With `--layout body25b` every model joint comes from its BODY_25B keypoint;
/// read as BODY_25 it draws a warning that names the fix, which a real BODY_25
/// directory does not.
#[test]
fn body25b_is_read_with_layout_and_suspected_without() {
    let dir = scratch("body25b");
    let frames = poses(40);
    let write_dir = |name: &str, layout: Layout| {
        let d = dir.join(name);
        std::fs::create_dir_all(&d).unwrap();
        for (i, p) in frames.iter().enumerate() {
            let people =
                json!([{"person_id": [-1], "pose_keypoints_2d": flat(&keypoints(layout, p))}]);
            write(
                &d.join(format!("walk_{i:012}_keypoints.json")),
                &json!({"version": 1.3, "people": people}),
            );
        }
        d
    };
    let b25 = write_dir("b25", Layout::OpenPoseBody25);
    let b25b = write_dir("b25b", Layout::OpenPoseBody25B);
    let camera = dir.join("camera.ron");
    std::fs::write(&camera, CAMERA_RON).unwrap();
    let lift = |input: &Path, extra: &[&str], out: &Path| {
        run(&strs(&lift_args(input, &camera, out, extra)))
    };
    let reference = dir.join("b25.json");
    let o = lift(&b25, &[], &reference);
    assert!(o.status.success() && !stderr(&o).contains("BODY_25B"), "{}", stderr(&o));
    let forced = dir.join("b25b.json");
    let o = lift(&b25b, &["--layout", "body25b"], &forced);
    assert!(o.status.success(), "{}", stderr(&o));
    let b = read_json(&forced);
    check_lifted(&b, 40);
    assert_eq!(b["input"]["layout"], "OpenPose BODY_25B");
    // Every model joint comes from its BODY_25B keypoint (Neck from Neck, not
    // the shoulders); the Waist, which BODY_25B lacks, is the hips' midpoint.
    for f in [0, 10, 39] {
        let px = |j: Joint| -> [f64; 2] {
            let k = &one(&b)["frames"][f]["keypoints_px"][j.index()];
            [k[0].as_f64().unwrap(), k[1].as_f64().unwrap()]
        };
        for j in Joint::ALL.into_iter().filter(|&j| j != Joint::Waist) {
            let want = frames[f].get(j).unwrap().pixel();
            let got = px(j);
            assert!((got[0] - want.x).abs() < 1e-9 && (got[1] - want.y).abs() < 1e-9, "{j:?}");
        }
        let (l, r, w) = (px(Joint::LeftHip), px(Joint::RightHip), px(Joint::Waist));
        assert!(
            (w[0] - 0.5 * (l[0] + r[0])).abs() < 1e-9 && (w[1] - 0.5 * (l[1] + r[1])).abs() < 1e-9
        );
    }
    // Without --layout the 75 numbers are read as BODY_25, and the misplaced
    // MidHip gets a warning that names the fix.
    let o = lift(&b25b, &[], &dir.join("guessed.json"));
    assert!(stderr(&o).contains("--layout body25b"), "{}", stderr(&o));
    // A layout of the wrong size is refused, naming both counts.
    let o = lift(&b25, &["--layout", "coco17"], &dir.join("bad.json"));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("25 keypoints") && stderr(&o).contains("17"), "{}", stderr(&o));
    let o = lift(&b25, &["--layout", "body26"], &dir.join("bad.json"));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// Nothing the user has is lost: an output naming the input, or inside the
/// input directory, is refused before anything is read; a truncated frame file
/// becomes a gap with a warning naming it (an error under `--strict`); a camera
/// file with absurd intrinsics is refused naming the file and the field.
#[test]
fn outputs_never_overwrite_inputs_and_one_corrupt_frame_is_a_gap() {
    let dir = scratch("nothing-lost");
    let input = dir.join("openpose");
    std::fs::create_dir_all(&input).unwrap();
    for (i, p) in poses(30).iter().enumerate() {
        let people = json!([{"pose_keypoints_2d": flat(&keypoints(Layout::OpenPoseBody25, p))}]);
        write(&input.join(format!("c_{i:012}_keypoints.json")), &json!({"people": people}));
    }
    // Frame 12 truncated mid-write, frame 20 not an OpenPose document.
    let truncated = input.join("c_000000000012_keypoints.json");
    let text = std::fs::read_to_string(&truncated).unwrap();
    std::fs::write(&truncated, &text[..text.len() / 2]).unwrap();
    std::fs::write(input.join("c_000000000020_keypoints.json"), "{\"version\": 1.3}").unwrap();
    let camera = dir.join("camera.ron");
    std::fs::write(&camera, CAMERA_RON).unwrap();
    let c = camera.to_str().unwrap();
    let i = input.to_str().unwrap();

    let out = dir.join("poses.json");
    let o = run(&["lift", "-i", i, "-c", c, "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("c_000000000012_keypoints.json") && err.contains("gap"), "{err}");
    assert!(err.contains("c_000000000020_keypoints.json"), "{err}");
    let v = read_json(&out);
    check_lifted(&v, 30);
    assert_eq!(one(&v)["frames"][12]["gap"], true);
    assert_eq!(one(&v)["frames"][20]["gap"], true);
    assert_eq!(one(&v)["frames"][13]["gap"], false);

    let strict = dir.join("strict.json");
    let args = lift_args(&input, &camera, &strict, &["--strict"]);
    rejects(&strs(&args), &strict, "c_000000000012_keypoints.json", 1);

    // The output inside the input directory, or the input file itself.
    let inside = input.join("poses.json");
    let o = run(&["lift", "-i", i, "-c", c, "-o", inside.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("inside the input directory") && !inside.exists());
    let one = input.join("c_000000000003_keypoints.json");
    let before = std::fs::read(&one).unwrap();
    let via_dots = format!("{}/../openpose/c_000000000003_keypoints.json", input.display());
    for target in [one.to_str().unwrap(), via_dots.as_str()] {
        let o = run(&["lift", "-i", one.to_str().unwrap(), "-c", c, "-o", target]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("the output is the input file"), "{}", stderr(&o));
    }
    assert_eq!(std::fs::read(&one).unwrap(), before, "the input was touched");
    let o = run(&["render", "-i", out.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_ne!(o.status.code(), Some(0), "{}", stderr(&o));

    // Absurd intrinsics: the camera file and the field, not a lifting error.
    let bad = dir.join("mm.ron");
    std::fs::write(&bad, "(fx: 35.0, fy: 35.0, cx: 512.0, cy: 515.0, width: 1000, height: 1000)")
        .unwrap();
    let target = dir.join("never.json");
    let args = lift_args(&input, &bad, &target, &[]);
    rejects(&strs(&args), &target, "mm.ron: camera: fx = 35", 1);
}

/// MediaPipe Pose saved to CSV in its three common layouts, the way scripts
/// write them: CRLF line ends, normalized coordinates (one overshooting 1),
/// empty fields where a landmark or the person was not seen, a frame with no row
/// at all. All three lift to the same poses as the same landmarks in JSON.
#[test]
fn mediapipe_csv_in_three_layouts_lifts_like_its_json() {
    let dir = scratch("mediapipe-csv");
    let n = 30;
    let frames = poses(n);
    // Normalized landmarks; frame 5 has nobody, frame 9 has no row at all in
    // the CSVs (and null in the JSON).
    let marks: Vec<Option<Vec<[f64; 3]>>> = frames
        .iter()
        .enumerate()
        .map(|(i, p)| {
            (i != 5 && i != 9).then(|| {
                keypoints(Layout::MediaPipe33, p)
                    .iter()
                    .map(|k| [k[0] / 1000.0, k[1] / 1000.0, k[2]])
                    .collect()
            })
        })
        .collect();
    let json_frames: Vec<Value> = marks
        .iter()
        .map(|m| match m {
            None => Value::Null,
            Some(m) => json!(
                m.iter()
                    .map(|k| if k[2] > 0.0 {
                        json!({"x": k[0], "y": k[1], "visibility": k[2]})
                    } else {
                        json!({"x": 0.0, "y": 0.0, "visibility": 0.0})
                    })
                    .collect::<Vec<_>>()
            ),
        })
        .collect();
    let json_in = dir.join("landmarks.json");
    write(&json_in, &json!({"image_size": [1000, 1000], "fps": 25, "frames": json_frames}));
    let cell = |k: &[f64; 3], v: usize| -> String {
        if k[2] > 0.0 {
            let val = [k[0], k[1], 0.01, k[2], 0.99][v];
            format!("{val:?}")
        } else {
            String::new()
        }
    };
    // Tasks API: frame_number,timestamp,landmark_J_{x,y,z,visibility,presence}.
    let mut tasks = String::from("frame_number,timestamp");
    for j in 0..33 {
        for a in ["x", "y", "z", "visibility", "presence"] {
            tasks += &format!(",landmark_{j}_{a}");
        }
    }
    // Legacy: frame,Lj_{x,y,z,visibility}.
    let mut legacy = String::from("frame");
    for j in 0..33 {
        for a in ["x", "y", "z", "visibility"] {
            legacy += &format!(",L{j}_{a}");
        }
    }
    let mut long = String::from("frame,landmark,x,y,z,visibility");
    for (i, m) in marks.iter().enumerate() {
        if i == 9 {
            continue;
        }
        let empty = vec![[0.0; 3]; 33];
        let m = m.as_ref().unwrap_or(&empty);
        tasks += &format!("\r\n{i},{}", i * 40);
        legacy += &format!("\r\n{i}");
        for (j, k) in m.iter().enumerate() {
            tasks += &(0..5).map(|v| format!(",{}", cell(k, v))).collect::<String>();
            legacy += &(0..4).map(|v| format!(",{}", cell(k, [0, 1, 2, 3][v]))).collect::<String>();
            if k[2] > 0.0 {
                long += &format!(
                    "\r\n{i},{j},{},{},{},{}",
                    cell(k, 0),
                    cell(k, 1),
                    cell(k, 2),
                    cell(k, 3)
                );
            }
        }
    }
    let camera = dir.join("camera.ron");
    std::fs::write(&camera, CAMERA_RON).unwrap();
    // The solves stop at a relative tolerance (1e-3), so their result depends
    // on the last bit of their input by up to centimetres where a joint's two
    // solutions meet (the defaults move this clip's right wrist at frame 10
    // by 24 mm between the JSON and the CSV); the formats are compared with
    // the solves run to convergence, in least squares: with the reprojection
    // kernel's flat tails the two runs still stop up to 0.3 mm apart. One
    // pass, forward: the backward pass's choice of each frame's parts is a
    // comparison of two solves' costs, which can tie to the last bit (with
    // the spine's term, session 18, one such tie moved this clip's frame 0 by
    // 0.15 mm through the clip smoothing).
    let converged = dir.join("converged.ron");
    std::fs::write(
        &converged,
        "(solver_rel_tol: 1e-12, max_iterations: 200, both_directions: false, terms: (reprojection_cauchy_spine: 0.0))",
    )
    .unwrap();
    let lift = |input: &Path, out: &Path| {
        let fps: &[&str] = if input.ends_with("tasks.csv") { &[] } else { &["--fps", "25"] };
        let params = ["--image-size", "1000x1000", "--params", converged.to_str().unwrap()];
        let args = lift_args(input, &camera, out, &[&params[..], fps].concat());
        run(&strs(&args))
    };
    let reference = dir.join("json.json");
    let o = lift(&json_in, &reference);
    assert!(o.status.success(), "{}", stderr(&o));
    let reference = read_json(&reference);
    // Only the Tasks layout has timestamps (40 ms: 25 frames per second); the
    // others are lifted with --fps 25, to compare like with like.
    for (name, text) in [("tasks.csv", &tasks), ("legacy.csv", &legacy), ("long.txt", &long)] {
        let input = dir.join(name);
        std::fs::write(&input, text).unwrap();
        let out = dir.join(format!("{name}.json"));
        let o = lift(&input, &out);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        assert!(stderr(&o).contains("guessed mediapipe (CSV)"), "{name}: {}", stderr(&o));
        let v = read_json(&out);
        check_lifted(&v, n);
        assert_eq!(one(&v)["frames"][5]["gap"], true, "{name}");
        assert_eq!(one(&v)["frames"][9]["gap"], true, "{name}");
        let flat = |v: &Value, f: usize| -> Vec<f64> {
            let k = one(v)["frames"][f]["keypoints_px"].as_array().unwrap().clone();
            k.iter().flat_map(|p| p.as_array().unwrap().iter().filter_map(Value::as_f64)).collect()
        };
        for f in (0..n).filter(|f| *f != 5 && *f != 9) {
            // The same keypoints, up to the last bit of a decimal round trip.
            let (a, b) = (flat(&reference, f), flat(&v, f));
            assert_eq!(a.len(), b.len(), "{name} frame {f}");
            let worst = a.iter().zip(&b).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
            assert!(worst < 1e-6, "{name} frame {f}: keypoints {worst} px from the JSON's");
            // Run to convergence, the same keypoints give the same joints.
            let (a, b) = (joints_of(&reference, f), joints_of(&v, f));
            let worst = a.iter().zip(&b).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
            assert!(worst < 1e-5, "{name} frame {f}: {worst} m from the JSON's");
        }
        if name == "tasks.csv" {
            assert!((v["fps"].as_f64().unwrap() - 25.0).abs() < 1e-9, "{}", v["fps"]);
        }
    }
    // Not MediaPipe, and a bad number: one line naming the file and the line.
    let bad = dir.join("bad.csv");
    let out = dir.join("bad.json");
    let args = lift_args(&bad, &camera, &out, &[]);
    std::fs::write(&bad, "a,b,c\r\n1,2,3\r\n").unwrap();
    rejects(&strs(&args), &out, "not MediaPipe Pose", 1);
    std::fs::write(&bad, "frame,landmark,x,y\n0,0,0.5,0.5\n0,1,abc,0.5\n").unwrap();
    rejects(&strs(&args), &out, "line 3: x \"abc\"", 1);
}

/// A stream of OpenPose frames on stdin, one JSON document per line (CRLF, an
/// empty frame among them). With `--to jsonl` the header and the lifted frames
/// come out while the input is still open: the first `--warmup` frames are
/// held for Step 1, every later one is written as soon as it arrives. Read
/// whole (`--to json`), the same lines lift exactly like the same frames as an
/// OpenPose directory.
#[test]
fn json_lines_on_stdin_stream_out_frame_by_frame() {
    use std::io::Write;
    let dir = scratch("stream");
    let camera = dir.join("camera.ron");
    std::fs::write(&camera, CAMERA_RON).unwrap();
    let frames = poses(40);
    let line = |i: usize, p: &Pose2| {
        let people = if i == 17 {
            json!([])
        } else {
            json!([{"pose_keypoints_2d": flat(&keypoints(Layout::OpenPoseBody25, p))}])
        };
        serde_json::to_string(&json!({"people": people})).unwrap() + "\r\n"
    };
    let mut child = spawn([
        "lift",
        "-i",
        "-",
        "-c",
        camera.to_str().unwrap(),
        "--to",
        "jsonl",
        "--warmup",
        "10",
    ]);
    let mut stdin = child.stdin.take().unwrap();
    let (rx, reader) = lines_of(&mut child);
    let wait = std::time::Duration::from_secs(20);
    // The warm-up, then five more: the header and 15 frames must arrive while
    // stdin stays open.
    for (i, p) in frames.iter().enumerate().take(15) {
        stdin.write_all(line(i, p).as_bytes()).unwrap();
    }
    stdin.flush().unwrap();
    let header: Value = serde_json::from_str(&rx.recv_timeout(wait).expect("no header")).unwrap();
    assert_eq!(header["format"], "g2opose-lifted-jsonl-v1");
    assert_eq!(header["joints"].as_array().unwrap().len(), 15);
    assert_eq!(header["warmup_frames"], 10);
    let mut got = Vec::new();
    for _ in 0..15 {
        got.push(
            serde_json::from_str::<Value>(&rx.recv_timeout(wait).expect("a frame held back"))
                .unwrap(),
        );
    }
    for (i, p) in frames.iter().enumerate().skip(15) {
        stdin.write_all(line(i, p).as_bytes()).unwrap();
    }
    drop(stdin);
    while let Ok(l) = rx.recv_timeout(wait) {
        got.push(serde_json::from_str(&l).unwrap());
    }
    let status = child.wait().unwrap();
    reader.join().unwrap();
    assert!(status.success());
    assert_eq!(got.len(), 40);
    for (i, f) in got.iter().enumerate() {
        assert_eq!(f["index"], i);
        assert_eq!(f["gap"], i == 17, "frame {i}");
        if let Some(j) = f["joints_m"].as_array() {
            assert_eq!(j.len(), 15);
            let z = j[0][2].as_f64().unwrap();
            assert!(z > 1.0 && z < 20.0, "frame {i}: depth {z}");
        }
    }

    // Read whole, JSON Lines lift like an OpenPose directory of the same frames.
    let text: String = frames.iter().enumerate().map(|(i, p)| line(i, p)).collect();
    let op = dir.join("openpose");
    std::fs::create_dir_all(&op).unwrap();
    for (i, l) in text.lines().enumerate() {
        std::fs::write(op.join(format!("s_{i:012}_keypoints.json")), l).unwrap();
    }
    let from_dir = dir.join("dir.json");
    let o = run(&strs(&lift_args(&op, &camera, &from_dir, &[])));
    assert!(o.status.success(), "{}", stderr(&o));
    let o =
        run_with_stdin(&["lift", "-i", "-", "-c", camera.to_str().unwrap(), "--to", "json"], &text);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("JSON Lines"), "{}", stderr(&o));
    let whole: Value = serde_json::from_slice(&o.stdout).unwrap();
    let reference = read_json(&from_dir);
    check_lifted(&whole, 40);
    for f in [0, 16, 18, 39] {
        assert_eq!(joints_of(&whole, f), joints_of(&reference, f), "frame {f}");
    }
}

/// A person who walks from 6 m to 3.5 m in front of the camera over 6 s and
/// stays there for 6 s, streamed as a detector would write it (OpenPose JSON Lines, `--fps 25`):
/// the streaming lifter follows the person's depth from the frames so far, so
/// the lifted Waist comes nearer in the proportion the person does (the
/// output's scale is the supposed depth's, so ratios, not metres, are the
/// truth's), and with the depth held (`--params` with `depth_window_s: 0`)
/// it stays at 5 m.
#[test]
fn a_stream_follows_a_person_walking_up_to_the_camera() {
    let dir = scratch("stream-depth");
    let camera_file = dir.join("camera.ron");
    std::fs::write(&camera_file, CAMERA_RON).unwrap();
    let n = 300;
    let depth = |k: usize| 6.0 - 2.5 * (k as f64 / (n / 2) as f64).min(1.0);
    let text: String = pipeline::synthetic::motion(n, 5.0)
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let shifted = p.positions_m.map(|q| q + nalgebra::Vector3::z() * (depth(k) - 5.0));
            let pose = pipeline::observe(&camera(), &shifted);
            let people =
                json!([{"pose_keypoints_2d": flat(&keypoints(Layout::OpenPoseBody25, &pose))}]);
            serde_json::to_string(&json!({"people": people})).unwrap() + "\n"
        })
        .collect();
    let waists = |extra: &[&str]| -> Vec<f64> {
        let (lines, _) =
            stream_lines(&camera_file, &[&["-q", "--fps", "25"], extra].concat(), &text);
        assert_eq!(lines.len(), n + 1);
        lines[1..].iter().map(|f| f["joints_m"][0][2].as_f64().unwrap()).collect()
    };
    let z = waists(&[]);
    // The mean Waist depth of the first and the last 50 frames, against the truth's.
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let lifted = mean(&z[n - 50..]) / mean(&z[..50]);
    let truth = mean(&(n - 50..n).map(depth).collect::<Vec<_>>())
        / mean(&(0..50).map(depth).collect::<Vec<_>>());
    assert!((lifted - truth).abs() < 0.03, "lifted {lifted:.3}, the person {truth:.3}");
    // Smoothly, without a step.
    for w in z.windows(2) {
        assert!((w[1] - w[0]).abs() < 0.05, "a step of {:.3} m", w[1] - w[0]);
    }
    let params = dir.join("held.ron");
    std::fs::write(&params, "(depth_window_s: 0.0)").unwrap();
    let held = waists(&["--params", params.to_str().unwrap()]);
    assert!(held.iter().all(|z| (z - 5.0).abs() < 0.1), "{:?}", &held[..5]);
}

/// `--lag 0.2` on a stream at 25 fps: each frame comes out 5 frames late
/// (the header says so), smoothed over the frames around it that have come
/// in, so the lifted motion of keypoints with 3 px of noise is steadier than
/// on arrival, and refit, so that on clean keypoints it projects nearer them
/// than without the refit; at the end of the input the held frames come out
/// too, every frame once and in order. A file is a whole clip: `--lag` there, or a
/// negative lag, is a usage error.
/// Pseudo-random pixel noise from `seed`: the sum of four centred uniforms,
/// scaled to a standard deviation of about `px`.
fn jitter(seed: u64, px: f64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        (0..4)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .sum::<f64>()
            * px
            / 0.58
    }
}

/// The mean second difference, metres, of a lifted stream's joints about
/// its Waist over its frames with a pose (`lines` after the header).
fn roughness(lines: &[Value]) -> f64 {
    let joints: Vec<Vec<[f64; 3]>> = lines[1..]
        .iter()
        .filter(|f| f["gap"] == false)
        .map(|f| {
            let j = f["joints_m"].as_array().unwrap();
            let at = |k: usize, a: usize| j[k][a].as_f64().unwrap() - j[0][a].as_f64().unwrap();
            (0..15).map(|k| [at(k, 0), at(k, 1), at(k, 2)]).collect()
        })
        .collect();
    let mut sum = 0.0;
    for w in joints.windows(3) {
        for ((a, b), c) in w[0].iter().zip(&w[1]).zip(&w[2]) {
            let d: f64 = (0..3).map(|x| (a[x] - 2.0 * b[x] + c[x]).powi(2)).sum();
            sum += d.sqrt();
        }
    }
    sum / (15 * (joints.len() - 2)) as f64
}

/// A stream whose 2D jitters (6 px, a detector on a small image) has each
/// frame's keypoints smoothed over the frames before it as they arrive, and
/// says so; nothing is written late, the output's keypoints are still the
/// input's, and the lift is steadier than with the smoothing switched off.
/// A clean stream is not smoothed.
#[test]
fn a_jittery_stream_is_smoothed_over_the_frames_before_each() {
    let dir = scratch("stream-jitter");
    let camera_file = dir.join("camera.ron");
    std::fs::write(&camera_file, CAMERA_RON).unwrap();
    let mut noise = jitter(0x2545_f491_4f6c_dd1d, 6.0);
    let n = 150;
    let frames = |jitter: &mut dyn FnMut() -> f64| -> String {
        poses(n)
            .iter()
            .map(|p| {
                let k: Vec<f64> = keypoints(Layout::OpenPoseBody25, p)
                    .iter()
                    .flat_map(|k| match k[2] {
                        0.0 => [0.0; 3],
                        c => [k[0] + jitter(), k[1] + jitter(), c],
                    })
                    .collect();
                serde_json::to_string(&json!({"people": [{"pose_keypoints_2d": k}]})).unwrap()
                    + "\r\n"
            })
            .collect()
    };
    let jittery = frames(&mut noise);
    let clean = frames(&mut || 0.0);
    let off = dir.join("off.ron");
    std::fs::write(&off, "(keypoint_smoothing_s: 0.0)").unwrap();
    let stream = |text: &str, extra: &[&str]| {
        stream_lines(&camera_file, &[&["--fps", "25"], extra].concat(), text)
    };
    let (smoothed, notes) = stream(&jittery, &[]);
    let (unsmoothed, quiet) = stream(&jittery, &["--params", off.to_str().unwrap()]);
    let said = "each frame's keypoints smoothed over the 0.20 s before it";
    assert!(notes.contains(said), "{notes}");
    assert!(!quiet.contains(said), "{quiet}");
    assert!(!stream(&clean, &[]).1.contains(said));
    assert_eq!(smoothed[0]["lag_frames"], 0);
    assert_eq!(smoothed.len(), n + 1);
    for (a, b) in smoothed[1..].iter().zip(&unsmoothed[1..]) {
        assert_eq!(a["keypoints_px"], b["keypoints_px"]);
    }
    // Steadier: the mean second difference of the joints about the Waist.
    let (r_on, r_off) = (roughness(&smoothed), roughness(&unsmoothed));
    assert!(r_on < 0.5 * r_off, "smoothed {r_on:.4} m, unsmoothed {r_off:.4} m");
}

#[test]
fn a_stream_with_a_lag_comes_out_late_and_smoothed() {
    use std::io::Write;
    let dir = scratch("stream-lag");
    let camera_file = dir.join("camera.ron");
    std::fs::write(&camera_file, CAMERA_RON).unwrap();
    let mut noise = jitter(0x9e37_79b9_7f4a_7c15, 3.0);
    let n = 120;
    let text: String = poses(n)
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let k: Vec<f64> = keypoints(Layout::OpenPoseBody25, p)
                .iter()
                .flat_map(|k| match k[2] {
                    0.0 => [0.0; 3],
                    c => [k[0] + noise(), k[1] + noise(), c],
                })
                .collect();
            let people = if i == 70 { json!([]) } else { json!([{"pose_keypoints_2d": k}]) };
            serde_json::to_string(&json!({"people": people})).unwrap() + "\n"
        })
        .collect();
    let base = ["lift", "-q", "-i", "-", "-c", camera_file.to_str().unwrap(), "--to", "jsonl"];
    let stream = |extra: &[&str]| {
        stream_lines(&camera_file, &[&["-q", "--fps", "25"], extra].concat(), &text).0
    };
    let late = stream(&["--lag", "0.2"]);
    let prompt = stream(&[]);
    assert_eq!(late[0]["lag_frames"], 5);
    assert_eq!(prompt[0]["lag_frames"], 0);
    assert_eq!(late.len(), n + 1);
    for (i, f) in late[1..].iter().enumerate() {
        assert_eq!(f["index"], i);
        assert_eq!(f["gap"], i == 70, "frame {i}");
        assert_eq!(f["keypoints_px"], prompt[i + 1]["keypoints_px"], "frame {i}");
    }
    // Steadier: the mean second difference of the joints about the Waist.
    let (r_late, r_prompt) = (roughness(&late), roughness(&prompt));
    assert!(r_late < 0.3 * r_prompt, "lagged {r_late:.4} m, on arrival {r_prompt:.4} m");

    // On clean keypoints the refit after the lag takes the smoothing's blur
    // back: the joints project nearer their keypoints than without it.
    let clean: String = poses(n)
        .iter()
        .map(|p| {
            let k = flat(&keypoints(Layout::OpenPoseBody25, p));
            serde_json::to_string(&json!({"people": [{"pose_keypoints_2d": k}]})).unwrap() + "\n"
        })
        .collect();
    let no_refit = dir.join("no-refit.ron");
    std::fs::write(&no_refit, "(refit_anchor: None)").unwrap();
    let px_off = |extra: &[&str]| {
        let args = [&["-q", "--fps", "25", "--lag", "0.2"], extra].concat();
        let (lines, _) = stream_lines(&camera_file, &args, &clean);
        let cam = camera();
        let (mut sum, mut count) = (0.0, 0);
        for f in &lines[1..] {
            for (j, k) in
                f["joints_m"].as_array().unwrap().iter().zip(f["keypoints_px"].as_array().unwrap())
            {
                let p = nalgebra::Point3::new(
                    j[0].as_f64().unwrap(),
                    j[1].as_f64().unwrap(),
                    j[2].as_f64().unwrap(),
                );
                let seen = cam.project(&p).unwrap();
                sum += (seen.x - k[0].as_f64().unwrap()).hypot(seen.y - k[1].as_f64().unwrap());
                count += 1;
            }
        }
        sum / count as f64
    };
    let (refit, unrefit) = (px_off(&[]), px_off(&["--params", no_refit.to_str().unwrap()]));
    assert!(refit < 0.5 * unrefit, "{refit:.2} px refit, {unrefit:.2} px without");

    // Late while the input is open: after the warm-up and 10 frames more, 15
    // frames have come out, not 20.
    let mut args: Vec<&str> = base.to_vec();
    args.extend(["--fps", "25", "--lag", "0.2", "--warmup", "10"]);
    let mut child = spawn(&args);
    let mut stdin = child.stdin.take().unwrap();
    let (rx, reader) = lines_of(&mut child);
    for l in text.lines().take(20) {
        stdin.write_all(format!("{l}\n").as_bytes()).unwrap();
    }
    stdin.flush().unwrap();
    let wait = std::time::Duration::from_secs(20);
    for k in 0..16 {
        rx.recv_timeout(wait).unwrap_or_else(|_| panic!("line {k} held back"));
    }
    assert!(rx.recv_timeout(std::time::Duration::from_millis(500)).is_err(), "not late");
    drop(stdin);
    let rest = std::iter::from_fn(|| rx.recv_timeout(wait).ok()).count();
    assert_eq!(rest, 5);
    assert!(child.wait().unwrap().success());
    reader.join().unwrap();

    let input = dir.join("clip.json");
    std::fs::write(&input, &text).unwrap();
    let out = dir.join("out.json");
    rejects(
        &strs(&lift_args(&input, &camera_file, &out, &["--lag", "0.2"])),
        &out,
        "--lag is for streams",
        2,
    );
    let o = run(&[&base[..], &["--lag", "-1"]].concat());
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--lag -1: expected seconds"), "{}", stderr(&o));
}

/// An MMPose evaluation dump over unrelated images: sparse numeric image ids,
/// one or two people per image. Each detection is lifted on its own, from
/// default proportions: lifting one image alone gives exactly what it gets
/// among the others. `--images` says so for ids that look like a sequence; a
/// clip too short for Step 1 gets the default proportions with a note.
#[test]
fn still_images_are_lifted_each_on_its_own() {
    let dir = scratch("stills");
    let camera = dir.join("camera.ron");
    std::fs::write(&camera, CAMERA_RON).unwrap();
    let frames = poses(60);
    let ids = [397133u64, 37777, 252219, 87038, 174482, 403385];
    let mut dets = Vec::new();
    for (n, &id) in ids.iter().enumerate() {
        let k = flat(&keypoints(Layout::Coco17, &frames[10 * n]));
        dets.push(json!({"image_id": id, "category_id": 1, "keypoints": k, "score": 0.9}));
        if n == 2 {
            let other = flat(&keypoints(Layout::Coco17, &frames[10 * n + 5]));
            let other: Vec<f64> =
                other.chunks(3).flat_map(|c| [c[0] - 150.0, c[1], c[2]]).collect();
            dets.push(json!({"image_id": id, "category_id": 1, "keypoints": other, "score": 0.7}));
        }
    }
    let lift = |name: &str, doc: &Value, extra: &[&str]| {
        let input = dir.join(format!("{name}.json"));
        write(&input, doc);
        let out = dir.join(format!("{name}-out.json"));
        let o = run(&strs(&lift_args(&input, &camera, &out, extra)));
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        (read_json(&out), stderr(&o))
    };
    let (all, log) = lift("dump", &Value::Array(dets.clone()), &[]);
    assert!(log.contains("still images") && log.contains("7 detection(s) in 6 image(s)"), "{log}");
    let f = one(&all)["frames"].as_array().unwrap();
    assert_eq!(f.len(), 7);
    // In image id order, the higher score first within an image.
    let names: Vec<&str> = f.iter().map(|x| x["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["37777", "87038", "174482", "252219", "252219", "397133", "403385"]);
    for x in f {
        assert_eq!(x["diagnostics"]["reinitialized"], true);
        assert_eq!(x["gap"], false);
    }
    // One image alone: the same numbers.
    let alone = Value::Array(vec![dets[2].clone()]);
    let (single, _) = lift("alone", &alone, &[]);
    assert_eq!(joints_of(&single, 0), joints_of(&all, 3));
    // --images on ids that look like frames 0, 1, 2, ...
    let sequence: Vec<Value> = dets
        .iter()
        .enumerate()
        .map(|(i, d)| {
            let mut d = d.clone();
            d["image_id"] = json!(i);
            d
        })
        .collect();
    let (v, log) = lift("forced", &Value::Array(sequence.clone()), &["--images"]);
    assert!(log.contains("still images:"), "{log}");
    assert_eq!(one(&v)["frames"].as_array().unwrap().len(), 7);
    assert_eq!(joints_of(&v, 6), joints_of(&all, 6));
    // Without it they are a (short) clip: Step 1 cannot run on 7 frames.
    let (v, log) = lift("short", &Value::Array(sequence), &[]);
    assert!(log.contains("default human proportions"), "{log}");
    assert!(!log.contains("still images"), "{log}");
    check_lifted(&v, 7);
}

/// A Pose2Sim / OpenCV calibration file with two cameras: `--view` picks one,
/// and lifting through it is lifting through the same intrinsics in RON.
#[test]
fn a_calibration_toml_view_lifts_like_the_same_camera_in_ron() {
    let dir = scratch("toml");
    let input = dir.join("openpose");
    std::fs::create_dir_all(&input).unwrap();
    for (i, p) in poses(30).iter().enumerate() {
        let people = json!([{"pose_keypoints_2d": flat(&keypoints(Layout::OpenPoseBody25, p))}]);
        write(&input.join(format!("v_{i:012}_keypoints.json")), &json!({"people": people}));
    }
    let toml = dir.join("Calib.toml");
    std::fs::write(
        &toml,
        "[cam_01]\nname = \"front\"\nsize = [ 1920.0, 1080.0,]\n\
         matrix = [ [ 1400.0, 0.0, 960.0,], [ 0.0, 1400.0, 540.0,], [ 0.0, 0.0, 1.0,],]\n\
         distortions = [ 0.0, 0.0, 0.0, 0.0,]\nrotation = [ 0.1, 0.2, 0.3,]\n\
         translation = [ 1.0, 0.0, 4.0,]\nfisheye = false\n\n\
         [cam_02]\nname = \"side\"\nsize = [ 1000.0, 1000.0,]\n\
         matrix = [ [ 1145.0, 0.0, 512.0,], [ 0.0, 1144.0, 515.0,], [ 0.0, 0.0, 1.0,],]\n\
         distortions = [ 0.0, 0.0, 0.0, 0.0,]\nrotation = [ 0.0, 1.57, 0.0,]\n\
         translation = [ 0.0, 0.0, 5.0,]\nfisheye = false\n\n[metadata]\nadjusted = false\nerror = 0.0\n",
    )
    .unwrap();
    let ron = dir.join("camera.ron");
    std::fs::write(&ron, CAMERA_RON).unwrap();
    let (a, b) = (dir.join("ron.json"), dir.join("toml.json"));
    let o = run(&strs(&lift_args(&input, &ron, &a, &[])));
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&strs(&lift_args(&input, &toml, &b, &["--view", "side"])));
    assert!(o.status.success(), "{}", stderr(&o));
    let (a, b) = (read_json(&a), read_json(&b));
    for f in [0, 15, 29] {
        assert_eq!(joints_of(&a, f), joints_of(&b, f), "frame {f}");
    }
    // Without --view the file's cameras are listed.
    let out = dir.join("never.json");
    let args = lift_args(&input, &toml, &out, &[]);
    rejects(&strs(&args), &out, "holds 2 cameras (cam_01 (front), cam_02 (side)); give --view", 1);
}

/// A broadcast of nine people, as OpenPose writes it: no track ids, everyone
/// listed in a new order in every frame. On each of three rows (6, 9 and 12 m
/// from the camera) one person walks right, one walks left, crossing it, and
/// one stands half a metre behind; the one walking left is hidden for five
/// frames as they cross. Returns the directory, the camera file and, per
/// person, its 2D per frame (`None` where hidden).
fn crowd_clip(dir: &Path, frames: usize) -> (PathBuf, PathBuf, Vec<Vec<Option<Pose2>>>) {
    let camera =
        Camera::pinhole(Intrinsics::new(1500.0, 1500.0, 960.0, 540.0, 1920, 1080).unwrap());
    let mut truth = vec![vec![None; frames]; 9];
    for (p, person) in truth.iter_mut().enumerate() {
        let (row, kind) = (p / 3, p % 3);
        let depth = 6.0 + 3.0 * row as f64;
        for (t, slot) in person.iter_mut().enumerate() {
            let s = t as f64 / (frames - 1) as f64;
            let (x, z) = match kind {
                0 => (-0.35 * depth + 0.7 * depth * s, depth),
                1 => (0.35 * depth - 0.7 * depth * s, depth),
                _ => (0.0, depth + 0.5),
            };
            if kind == 1 && (s - 0.5).abs() * (frames - 1) as f64 <= 2.0 {
                continue;
            }
            let pose = pipeline::synthetic::frame(t + 97 * p, 5.0);
            let w = pose.get(Joint::Waist).coords;
            let joints = pose.positions_m.map(|q| q - w + Vector3::new(x, 0.3, z));
            *slot = Some(pipeline::observe(&camera, &joints));
        }
    }
    let input = dir.join("crowd");
    std::fs::create_dir_all(&input).unwrap();
    for t in 0..frames {
        let mut people: Vec<Value> = truth
            .iter()
            .filter_map(|p| p[t].as_ref())
            .map(|p| json!({"person_id": [-1], "pose_keypoints_2d": flat(&keypoints(Layout::OpenPoseBody25, p))}))
            .collect();
        let n = people.len();
        people.rotate_left((t * 5) % n);
        if t % 2 == 1 {
            people.reverse();
        }
        write(
            &input.join(format!("match_{t:012}_keypoints.json")),
            &json!({"version": 1.3, "people": people}),
        );
    }
    let camera_file = dir.join("broadcast.ron");
    std::fs::write(
        &camera_file,
        "(fx: 1500.0, fy: 1500.0, cx: 960.0, cy: 540.0, width: 1920, height: 1080)",
    )
    .unwrap();
    (input, camera_file, truth)
}

/// Which of [`crowd_clip`]'s people a lifted frame `t` is: the one whose
/// Waist keypoint it carries.
fn crowd_person(truth: &[Vec<Option<Pose2>>], frame: &Value, t: usize) -> Option<usize> {
    let k = &frame["keypoints_px"][Joint::Waist.index()];
    let (u, w) = (k[0].as_f64()?, k[1].as_f64()?);
    (0..truth.len()).find(|&p| {
        truth[p][t].as_ref().is_some_and(|q| {
            let k = q.get(Joint::Waist).unwrap().pixel();
            (k.x - u).abs() < 1e-3 && (k.y - w).abs() < 1e-3
        })
    })
}

#[test]
fn a_crowd_clip_gives_everyone_as_one_long_track() {
    let dir = scratch("crowd");
    const FRAMES: usize = 90;
    let (input, camera, truth) = crowd_clip(&dir, FRAMES);
    let crowd = |extra: &[&str]| lift_with(&input, &camera, extra);
    let out = dir.join("crowd.json");
    let o = crowd(&["-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let log = stderr(&o);
    assert!(log.contains("9 track(s) of people; lifting 9"), "{log}");
    let v = read_json(&out);
    assert_eq!(v["format"], "g2opose-lifted-v2");
    let people = v["people"].as_array().unwrap();
    assert_eq!(people.len(), 9);
    // Each lifted person is one true person in every frame it holds, over all
    // of that person's visible frames, and the hidden frames are gaps.
    let mut claimed = [false; 9];
    for person in people {
        let frames = person["frames"].as_array().unwrap();
        assert_eq!(frames.len(), FRAMES);
        let first = frames.iter().position(|f| !f["gap"].as_bool().unwrap()).unwrap();
        let whose = crowd_person(&truth, &frames[first], first).unwrap();
        assert!(!claimed[whose], "person {whose} is lifted twice");
        claimed[whose] = true;
        for (t, f) in frames.iter().enumerate() {
            match &truth[whose][t] {
                None => assert_eq!(f["gap"], true, "person {whose}, frame {t}"),
                Some(_) => {
                    assert_eq!(
                        crowd_person(&truth, f, t),
                        Some(whose),
                        "person {whose}, frame {t}"
                    );
                    assert_eq!(f["gap"], false);
                }
            }
        }
    }
    // CSV: a person column with every id; BVH: one file per person.
    let csv = dir.join("crowd.csv");
    let o = crowd(&["-o", csv.to_str().unwrap(), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut ids: Vec<&str> = text.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
    ids.dedup();
    assert_eq!(ids, ["0", "1", "2", "3", "4", "5", "6", "7", "8"]);
    assert_eq!(text.lines().count(), 1 + 9 * FRAMES * 15);
    let bvh = dir.join("crowd.bvh");
    let o = crowd(&["-o", bvh.to_str().unwrap(), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for id in 0..9 {
        let p = dir.join(format!("crowd.p{id}.bvh"));
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.starts_with("HIERARCHY") && text.contains(&format!("Frames: {FRAMES}")));
    }
    assert!(!bvh.exists(), "several people write NAME.pID.bvh only");
    // BVH of several people to standard output is refused; one person is not.
    let o = crowd(&["--to", "bvh"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--person ID"), "{}", stderr(&o));
    let o = crowd(&["--to", "bvh", "--person", "largest", "-q"]);
    assert!(o.status.success() && o.stdout.starts_with(b"HIERARCHY"), "{}", stderr(&o));
    // render draws everyone of a frame: nine skeletons in each of three panels.
    let svg = dir.join("crowd.svg");
    let o =
        run(&["render", "-i", out.to_str().unwrap(), "-o", svg.to_str().unwrap(), "--frame", "10"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let lines = std::fs::read_to_string(&svg).unwrap().matches("<line").count();
    let one_frame = {
        let single = dir.join("single.json");
        let o = crowd(&["-o", single.to_str().unwrap(), "--person", "4", "-q"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let svg1 = dir.join("single.svg");
        let o = run(&[
            "render",
            "-i",
            single.to_str().unwrap(),
            "-o",
            svg1.to_str().unwrap(),
            "--frame",
            "10",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read_to_string(&svg1).unwrap().matches("<line").count()
    };
    assert!(lines >= 8 * one_frame, "{lines} lines against {one_frame} for one person");
}

/// OpenCV extrinsics: world to camera.
type Placement = (Rotation3<f64>, Vector3<f64>);

/// A Pose2Sim-style calibration of three cameras 5 m around the origin, 1.6 m
/// up, looking at a point 1 m above the floor (world z up, OpenCV extrinsics:
/// `X_camera = R X_world + t`). Returns the TOML and each camera's `(R, t)`.
fn three_cameras() -> (String, Vec<Placement>) {
    let mut toml = String::new();
    let mut out = Vec::new();
    for (k, angle) in [0.0f64, 100.0, 220.0].iter().enumerate() {
        let a = angle.to_radians();
        let centre = Vector3::new(5.0 * a.cos(), 5.0 * a.sin(), 1.6);
        let z = (Vector3::new(0.0, 0.0, 1.0) - centre).normalize();
        let x = z.cross(&Vector3::z()).normalize();
        let y = z.cross(&x);
        let r = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_rows(&[
            x.transpose(),
            y.transpose(),
            z.transpose(),
        ]));
        let t = -(r * centre);
        let rv = r.scaled_axis();
        toml += &format!(
            "[cam_0{}]\nname = \"cam_0{}\"\nsize = [ 1000.0, 1000.0,]\nmatrix = [ [ 1145.0, 0.0, 512.0,], [ 0.0, 1144.0, 515.0,], [ 0.0, 0.0, 1.0,],]\ndistortions = [ 0.0, 0.0, 0.0, 0.0,]\nrotation = [ {}, {}, {},]\ntranslation = [ {}, {}, {},]\nfisheye = false\n\n",
            k + 1,
            k + 1,
            rv.x,
            rv.y,
            rv.z,
            t.x,
            t.y,
            t.z
        );
        out.push((r, t));
    }
    toml += "[metadata]\nadjusted = false\nerror = 0.0\n";
    (toml, out)
}

/// Two people walking in place 1.6 m apart, in the world frame (z up), per frame.
fn two_people_world(frames: usize) -> Vec<[Vec<nalgebra::Point3<f64>>; 2]> {
    (0..frames)
        .map(|t| {
            std::array::from_fn(|p| {
                let pose = pipeline::synthetic::frame(t + 300 * p, 5.0);
                let w = pose.get(Joint::Waist);
                let at = Vector3::new(0.0, if p == 0 { -0.8 } else { 0.8 }, 0.95);
                // The synthetic frame: x right, y down, z away; to x, z up, y away.
                pose.positions_m
                    .iter()
                    .map(|q| {
                        let d = q - w;
                        nalgebra::Point3::from(at + Vector3::new(d.x, d.z, -d.y))
                    })
                    .collect()
            })
        })
        .collect()
}

#[test]
fn several_calibrated_views_are_lifted_together_and_in_the_world_frame() {
    let dir = scratch("views");
    const FRAMES: usize = 60;
    let (toml, cams) = three_cameras();
    let calib = dir.join("Calib.toml");
    std::fs::write(&calib, &toml).unwrap();
    let world = two_people_world(FRAMES);
    let cam = camera();
    let mut inputs = Vec::new();
    for (v, (r, t)) in cams.iter().enumerate() {
        let folder = dir.join(format!("cam_0{}_json", v + 1));
        std::fs::create_dir_all(&folder).unwrap();
        for (f, people) in world.iter().enumerate() {
            let mut listed: Vec<Value> = people
                .iter()
                .map(|joints| {
                    let in_camera: Vec<nalgebra::Point3<f64>> =
                        joints.iter().map(|p| nalgebra::Point3::from(r * p.coords + t)).collect();
                    let pose = pipeline::observe(&cam, &in_camera.try_into().unwrap());
                    json!({"person_id": [-1], "pose_keypoints_2d": flat(&keypoints(Layout::OpenPoseBody25, &pose))})
                })
                .collect();
            // Each view lists the two people in its own order.
            if (v + f) % 2 == 1 {
                listed.reverse();
            }
            write(&folder.join(format!("v_{f:012}_keypoints.json")), &json!({"people": listed}));
        }
        inputs.push(folder);
    }
    let out = dir.join("scene.json");
    let mut args = vec!["lift"];
    for i in &inputs {
        args.extend(["-i", i.to_str().unwrap()]);
    }
    args.extend(["-c", calib.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("2 track(s) matched") || stderr(&o).contains("4 track(s) matched"),
        "{}",
        stderr(&o)
    );
    let lifted: Vec<Value> =
        (1..=3).map(|v| read_json(&dir.join(format!("scene.cam_0{v}.json")))).collect();
    // Person p of every view is one true person: its Waist pixel is the
    // truth's through that view's camera, in every frame.
    for (v, l) in lifted.iter().enumerate() {
        let (r, t) = &cams[v];
        for person in l["people"].as_array().unwrap() {
            let id = person["id"].as_i64().unwrap() as usize;
            let frames = person["frames"].as_array().unwrap();
            let whose = (0..2)
                .find(|&p| {
                    let w = cam
                        .project(&nalgebra::Point3::from(r * world[0][p][0].coords + t))
                        .unwrap();
                    let k = &frames[0]["keypoints_px"][0];
                    (k[0].as_f64().unwrap() - w.x).abs() < 1e-3
                })
                .unwrap();
            for (f, frame) in frames.iter().enumerate() {
                let w = cam
                    .project(&nalgebra::Point3::from(r * world[f][whose][0].coords + t))
                    .unwrap();
                let k = &frame["keypoints_px"][0];
                assert!(
                    (k[0].as_f64().unwrap() - w.x).abs() < 1e-3,
                    "view {v}, person {id}, frame {f}"
                );
            }
            // The same id is the same person in every view.
            let first = &lifted[0]["people"]
                .as_array()
                .unwrap()
                .iter()
                .find(|p| p["id"] == person["id"])
                .unwrap();
            let w0 = &first["frames"][0]["joints_world_m"][0];
            let wv = &frames[0]["joints_world_m"][0];
            assert!((w0[0].as_f64().unwrap() - wv[0].as_f64().unwrap()).abs() < 0.01);
            // Step 1 over every view: one set of proportions per person.
            let ratio = |p: &Value| {
                let l: Vec<f64> = p["bone_lengths_m"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect();
                l.iter().map(|x| x / l[0]).collect::<Vec<f64>>()
            };
            for (a, b) in ratio(person).iter().zip(ratio(first)) {
                assert!((a - b).abs() < 1e-9);
            }
            // The world frame: the Waist where it is (triangulated from
            // noise-free 2D), the rest as lifted, in metres.
            let mut error = 0.0;
            for (f, frame) in frames.iter().enumerate() {
                let joints = frame["joints_world_m"].as_array().unwrap();
                for (j, p) in joints.iter().enumerate() {
                    let p: Vec<f64> =
                        p.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
                    let d = (nalgebra::Point3::new(p[0], p[1], p[2]) - world[f][whose][j]).norm();
                    // Off only by what the clip smoothing moved it off its ray.
                    if j == 0 {
                        assert!(d < 0.005, "view {v}, frame {f}: the Waist is {d} m off");
                    }
                    error += d / (15 * FRAMES) as f64;
                }
            }
            assert!(error < 0.15, "view {v}, person {id}: {error} m from the truth on average");
        }
    }
    // Several people without extrinsics cannot be matched; counts must agree.
    let ron = dir.join("cam.ron");
    std::fs::write(&ron, CAMERA_RON).unwrap();
    let bad = dir.join("bad.json");
    let two = |extra: &[&str]| {
        let mut args =
            vec!["lift", "-i", inputs[0].to_str().unwrap(), "-i", inputs[1].to_str().unwrap()];
        args.extend(extra);
        run(&args)
    };
    let (r, b) = (ron.to_str().unwrap(), bad.to_str().unwrap());
    let o = two(&["-c", r, "-c", r, "-o", b]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("rotation and translation"), "{}", stderr(&o));
    let o = two(&["-c", r, "-c", r, "-c", r, "-o", b]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("3 --camera for 2 --input"), "{}", stderr(&o));
    let o = two(&["-c", calib.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("one file per view"), "{}", stderr(&o));
    assert!(!dir.join("bad.cam.json").exists());
}

#[test]
fn alphapose_results_follow_idx_in_file_name_order() {
    // AlphaPose with tracking: image ids are file names, `idx` the person.
    let dir = scratch("alphapose");
    let frames = poses(30);
    let mut dets = Vec::new();
    for (i, p) in frames.iter().enumerate() {
        let k = flat(&keypoints(Layout::Coco17, p));
        let other: Vec<f64> = k.chunks(3).flat_map(|c| [c[0] - 250.0, c[1], c[2]]).collect();
        dets.push(json!({"image_id": format!("{i}.jpg"), "category_id": 1, "keypoints": k, "score": 2.1, "idx": 4}));
        dets.push(json!({"image_id": format!("{i}.jpg"), "category_id": 1, "keypoints": other, "score": 2.7, "idx": 9}));
    }
    dets.reverse();
    let input = dir.join("alphapose-results.json");
    write(&input, &Value::Array(dets));
    let lift_to = |out: &Path| {
        let (i, o) = (input.to_str().unwrap(), out.to_str().unwrap());
        run(&["lift", "-i", i, "--image-size", "1000x1000", "-o", o, "-q"])
    };
    let out = dir.join("poses.json");
    let o = lift_to(&out);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = read_json(&out);
    let people = v["people"].as_array().unwrap();
    assert_eq!(people.iter().map(|p| p["id"].as_i64().unwrap()).collect::<Vec<_>>(), [4, 9]);
    // 2.jpg before 10.jpg: frames in the order of the numbers in their names.
    let names: Vec<&str> = people[0]["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["name"].as_str().unwrap())
        .collect();
    let expected: Vec<String> = (0..30).map(|i| format!("{i}.jpg")).collect();
    assert_eq!(names, expected);
    let k = &people[0]["frames"][12]["keypoints_px"][Joint::LeftWrist.index()];
    let want = frames[12].get(Joint::LeftWrist).unwrap().pixel();
    assert!((k[0].as_f64().unwrap() - want.x).abs() < 1e-6);

    // The CSV names each row's image, so that rows join back to the frames
    // (read by an independent CSV reader).
    let csv_out = dir.join("poses.csv");
    let o = lift_to(&csv_out);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut reader = csv::Reader::from_path(&csv_out).unwrap();
    let header = reader.headers().unwrap().clone();
    assert_eq!(header.iter().take(4).collect::<Vec<_>>(), ["person", "frame", "name", "joint"]);
    let rows: Vec<csv::StringRecord> = reader.records().collect::<Result<_, _>>().unwrap();
    assert_eq!(rows.len(), 2 * 30 * 15);
    for (i, row) in rows.iter().enumerate() {
        let (person, frame) = (i / (30 * 15), i / 15 % 30);
        assert_eq!(row[0], people[person]["id"].to_string());
        assert_eq!(row[1], frame.to_string());
        assert_eq!(row[2], expected[frame]);
    }
}

/// A detector that jitters by 5 px: `g2opose lift` measures the jitter, says
/// so, and smooths the keypoints, which brings the lifted joints' projections
/// nearer the noise-free 2D than the same clip lifted without
/// (`keypoint_smoothing_s: 0`); clean 2D is left as it is, with no note.
#[test]
fn a_jittery_clip_is_smoothed_before_lifting_and_says_so() {
    let dir = scratch("jitter");
    // Seeded standard normals (xorshift and Box-Muller).
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut rng = move || {
        let (u, v) = (uniform().max(1e-300), uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    };
    let frame = |p: &Pose2, rng: &mut dyn FnMut() -> f64, sigma: f64| {
        let k: Vec<Value> = keypoints(Layout::Model15, p)
            .iter()
            .map(|k| json!([k[0] + sigma * rng(), k[1] + sigma * rng(), k[2]]))
            .collect();
        Value::Array(k)
    };
    let clean = poses(400);
    let write_clip = |name: &str, frames: Vec<Value>| {
        let path = dir.join(name);
        let doc = json!({"format": "g2opose-keypoints-v1", "layout": "g2opose15", "fps": 50, "frames": frames});
        write(&path, &doc);
        path
    };
    let jittery =
        write_clip("jittery.json", clean.iter().map(|p| frame(p, &mut rng, 5.0)).collect());
    let steady = write_clip("steady.json", clean.iter().map(|p| frame(p, &mut rng, 0.0)).collect());
    let camera_file = dir.join("camera.ron");
    std::fs::write(&camera_file, CAMERA_RON).unwrap();
    // The 3D's own whole-clip smoothing is off in both runs compared: it
    // blends frames whose limbs took different depth branches, which moves
    // the joints off their rays by amounts the output rules change (with it,
    // 6.8 against 8.1 px before the wrist rule, 7.0 against 7.7 after the
    // elbow term). Without it, every joint lies on the ray of the 2D it was
    // lifted from.
    let on = dir.join("on.ron");
    std::fs::write(&on, "(clip_smoothing_s: 0.0)").unwrap();
    let off = dir.join("off.ron");
    std::fs::write(&off, "(keypoint_smoothing_s: 0.0, clip_smoothing_s: 0.0)").unwrap();
    // Lifts `input`, returning stderr and how far the lifted joints project
    // from the noise-free 2D, mean pixels. (Their depth is not compared: on
    // this adversarial walk a limb takes its mirrored branch for long runs on
    // small changes of its input, either way.)
    let lift = |input: &Path, extra: &[&str]| {
        let out = dir.join("out.json");
        let args = lift_args(input, &camera_file, &out, extra);
        let o = run(&strs(&args));
        assert!(o.status.success(), "{}", stderr(&o));
        let v = read_json(&out);
        let (mut total, mut n) = (0.0, 0);
        for (i, p) in clean.iter().enumerate() {
            let j = joints_of(&v, i);
            for (c, joint) in j.chunks(3).zip(Joint::ALL) {
                let projected = camera().project(&nalgebra::Point3::new(c[0], c[1], c[2])).unwrap();
                total += (projected - p.get(joint).unwrap().pixel()).norm();
                n += 1;
            }
        }
        (stderr(&o), total / f64::from(n))
    };
    let (said, _) = lift(&jittery, &[]);
    assert!(said.contains("keypoints smoothed over 0.1 s"), "{said}");
    let (said_on, smoothed) = lift(&jittery, &["--params", on.to_str().unwrap()]);
    assert!(said_on.contains("keypoints smoothed over 0.1 s"), "{said_on}");
    let (said_off, unsmoothed) = lift(&jittery, &["--params", off.to_str().unwrap()]);
    assert!(!said_off.contains("smoothed"), "{said_off}");
    // 2.9 px against 5.8: the smoothing halves the 5 px jitter the lift sees.
    assert!(smoothed < 0.7 * unsmoothed, "{smoothed} px smoothed against {unsmoothed} px");
    let (said, _) = lift(&steady, &[]);
    assert!(!said.contains("smoothed"), "{said}");
}

#[test]
fn camera_height_sets_the_metric_scale_from_the_floor() {
    use pipeline::scene::mounting_up;
    let dir = scratch("camera-height");
    // The synthetic person seen by a camera 12 degrees below level, rolled
    // by 2: the poses turned about the camera centre (docs/cli.md).
    let (input, camera_file, truth, height) = mounted_clip(&dir);
    let own = read_json(&input);
    let up = mounting_up(12.0, 2.0);
    let spine = pipeline::synthetic::LENGTHS_M[0];
    let lift = |extra: &[&str]| {
        let o = lift_with(&input, &camera_file, extra);
        assert!(o.status.success(), "{}", stderr(&o));
        (serde_json::from_slice::<Value>(&o.stdout).unwrap(), stderr(&o))
    };
    let h = format!("{height}");
    let (mounted, _) =
        lift(&["-q", "--camera-height", &h, "--camera-pitch", "12", "--camera-roll", "2"]);
    let person = one(&mounted);
    assert_eq!(person["scale"]["kind"], "camera_height");
    let near = |v: &Value, x: f64| (v.as_f64().unwrap() - x).abs() < 1e-12;
    assert!(near(&person["scale"]["value"], height));
    let floor = &person["floor"];
    assert!(near(&floor["camera_height_m"], height) && near(&floor["pitch_deg"], 12.0));
    let got: Vec<f64> =
        floor["up"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert!((got[0] - up.x).abs() + (got[1] - up.y).abs() + (got[2] - up.z).abs() < 1e-12);
    // The lifted person is the true size and at the true depth, within 5 %.
    let lengths: Vec<f64> =
        person["bone_lengths_m"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert!((lengths[0] / spine - 1.0).abs() < 0.05, "spine {} m against {spine}", lengths[0]);
    let mut depth: Vec<f64> =
        (0..300).map(|f| person_joints(person, f)[2] / truth[f].positions_m[0].z).collect();
    depth.sort_by(f64::total_cmp);
    assert!((depth[150] - 1.0).abs() < 0.05, "Waist depth ratio {}", depth[150]);
    // Without the mounting the scale is the supposed depth's, and the poses
    // are the same up to scale about the camera centre.
    let (plain, _) = lift(&["-q"]);
    assert_eq!(one(&plain)["scale"]["kind"], "supposed_depth");
    assert!(one(&plain).get("floor").is_none());
    let k = lengths[0] / one(&plain)["bone_lengths_m"][0].as_f64().unwrap();
    let (a, b) = (joints_of(&plain, 100), person_joints(person, 100));
    assert!(a.iter().zip(&b).all(|(a, b)| (b - k * a).abs() < 1e-9));
    // Its BVH stands on the floor: the world is the floor's (Y up, the origin
    // on the floor under the camera), and it reads back to the JSON's joints.
    let bvh = dir.join("mounted.bvh");
    let mounting = ["--camera-height", &h, "--camera-pitch", "12", "--camera-roll", "2"];
    let o = lift_with(
        &input,
        &camera_file,
        &[&mounting[..], &["-q", "-o", bvh.to_str().unwrap()]].concat(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let (x, z) = {
        let x = (Vector3::x() - up.into_inner() * up.x).normalize();
        (x, x.cross(&up))
    };
    let world_to_camera =
        |w: Vector3<f64>| x * w.x + up.into_inner() * w.y + z * w.z - up.into_inner() * height;
    let worst = bvh_round_trip(&std::fs::read(&bvh).unwrap(), &mounted, &world_to_camera);
    assert!(worst < 1e-4, "BVH joints {worst} m from the JSON's");
    // In that world the lower ankle rests on Y = the ankle's height in a
    // quarter of the frames, and the person is upright: the camera's world
    // tilts the mean torso by about the pitch more than the floor's does.
    let to_world = |p: Vector3<f64>| {
        let q = p + up.into_inner() * height;
        Vector3::new(q.dot(&x), q.dot(&up), q.dot(&z))
    };
    let mut torso = Vector3::zeros();
    let mut camera_torso = Vector3::zeros();
    let mut ankles = Vec::new();
    for f in 0..300 {
        let j = person_joints(person, f);
        let at = |k: usize| Vector3::new(j[3 * k], j[3 * k + 1], j[3 * k + 2]);
        ankles.push(
            to_world(at(Joint::LeftAnkle.index())).y.min(to_world(at(Joint::RightAnkle.index())).y),
        );
        let t = at(Joint::Neck.index()) - at(Joint::Waist.index());
        torso +=
            (to_world(at(Joint::Neck.index())) - to_world(at(Joint::Waist.index()))).normalize();
        camera_torso += Vector3::new(t.x, -t.y, -t.z).normalize();
    }
    ankles.sort_by(f64::total_cmp);
    let ankle = pipeline::scene::ANKLE_HEIGHT_SPINE * lengths[0];
    assert!((ankles[75] - ankle).abs() < 1e-6, "{} against {ankle}", ankles[75]);
    let tilt = |v: Vector3<f64>| v.normalize().y.acos().to_degrees();
    // 9.5 and 21.3 degrees when written: the synthetic person leans.
    let (floor_tilt, camera_tilt) = (tilt(torso), tilt(camera_torso));
    assert!(floor_tilt < 12.0 && camera_tilt - floor_tilt > 9.0, "{floor_tilt} {camera_tilt}");
    // Its picture draws the floor in the side view.
    let json_out = dir.join("mounted.json");
    let o = lift_with(
        &input,
        &camera_file,
        &[&mounting[..], &["-q", "-o", json_out.to_str().unwrap()]].concat(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = dir.join("mounted.svg");
    let o = run(&[
        "render",
        "-i",
        json_out.to_str().unwrap(),
        "--frame",
        "100",
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert_eq!(text.matches("<line").count(), 14 * 4 + 1, "four skeletons and the floor");
    assert!(text.contains("rgb(120,150,90)") && text.contains(">floor<"), "{text}");
    // A clip that shows its ankles in only 5 frames keeps the supposed depth,
    // and says so.
    let no_feet = json!({
        "format": "g2opose-keypoints-v1", "layout": "g2opose15", "image_size": [1000, 1000],
        "frames": own["frames"].as_array().unwrap().iter().enumerate().map(|(i, f)| {
            let mut f = f.clone();
            for j in [Joint::LeftAnkle, Joint::RightAnkle] {
                if i >= 5 {
                    f[j.index()] = json!([0, 0, 0]);
                }
            }
            f
        }).collect::<Vec<_>>(),
    });
    let footless = dir.join("footless.json");
    write(&footless, &no_feet);
    let o = lift_with(&footless, &camera_file, &["--camera-height", "2", "--camera-pitch", "12"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("--camera-height not applied"), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(one(&v)["scale"]["kind"], "supposed_depth");
    // So does a pitch alone, which then places no floor.
    let o = lift_with(&footless, &camera_file, &["--camera-pitch", "12"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("no floor placed from --camera-pitch"), "{}", stderr(&o));
    assert!(one(&serde_json::from_slice::<Value>(&o.stdout).unwrap()).get("floor").is_none());
    // Bad mountings are usage errors that name the flag.
    let out = dir.join("out.json");
    let i = input.to_str().unwrap();
    let o = out.to_str().unwrap();
    rejects(
        &["lift", "-i", i, "-o", o, "--camera-height", "500", "--camera-pitch", "10"],
        &out,
        "--camera-height 500",
        2,
    );
    rejects(
        &["lift", "-i", i, "-o", o, "--camera-height", "2", "--camera-pitch", "95"],
        &out,
        "--camera-pitch 95",
        2,
    );
    // A stream takes its floor from its warm-up: the header says so, and
    // every line is at that scale.
    let lines = jsonl_lines(&own);
    let stream = |extra: &[&str]| stream_lines(&camera_file, &[&["-q"], extra].concat(), &lines).0;
    let streamed = stream(&["--camera-height", &h, "--camera-pitch", "12", "--camera-roll", "2"]);
    assert_eq!(streamed.len(), 301);
    assert_eq!(streamed[0]["scale"]["kind"], "camera_height");
    assert!(near(&streamed[0]["floor"]["camera_height_m"], height));
    let plain_stream = stream(&[]);
    assert_eq!(plain_stream[0]["scale"]["kind"], "supposed_depth");
    assert!(plain_stream[0].get("floor").is_none());
    let ks = streamed[0]["bone_lengths_m"][0].as_f64().unwrap()
        / plain_stream[0]["bone_lengths_m"][0].as_f64().unwrap();
    // The streaming lifter holds the Waist at the supposed depth, so the
    // stream's Waist is the floor's scale times 5 m: within 5 % of the truth
    // (0.6 % when written).
    let waist = |v: &Value| v["joints_m"][0][2].as_f64().unwrap();
    for i in [1, 100, 300] {
        assert!((waist(&streamed[i]) - ks * waist(&plain_stream[i])).abs() < 1e-9);
    }
    let r = waist(&streamed[150]) / truth[149].positions_m[0].z;
    assert!((r - 1.0).abs() < 0.05, "Waist depth ratio {r} in the stream");
    for args in [
        vec!["lift", "-i", i, "-o", o, "--camera-roll", "2"],
        vec!["lift", "-i", i, "-o", o, "--camera-height", "2"],
        vec![
            "lift",
            "-i",
            i,
            "-o",
            o,
            "--camera-height",
            "2",
            "--camera-pitch",
            "10",
            "--height",
            "1.7",
        ],
    ] {
        let r = run(&args);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {}", stderr(&r));
        assert!(!out.exists() || std::fs::read_to_string(&out).unwrap() == "previous result");
    }
}

/// The synthetic person of the test above, seen by a camera 12 degrees below
/// level and rolled by 2, as a keypoint file and the camera's file; the true
/// poses; the camera's true height above the floor under them.
fn mounted_clip(dir: &Path) -> (PathBuf, PathBuf, Vec<skeleton::Pose3>, f64) {
    use pipeline::scene::{floor_under, mounting_up};
    let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), 2f64.to_radians())
        * Rotation3::from_axis_angle(&Vector3::x_axis(), 12f64.to_radians());
    let truth: Vec<skeleton::Pose3> = pipeline::synthetic::motion(300, 4.5)
        .iter()
        .map(|p| skeleton::Pose3 { positions_m: p.positions_m.map(|x| turn * x) })
        .collect();
    let spine = pipeline::synthetic::LENGTHS_M[0];
    let up = mounting_up(12.0, 2.0);
    let height =
        floor_under(truth.iter().map(|p| (p, [true, true])), up, spine).unwrap().camera_height();
    let own = json!({
        "format": "g2opose-keypoints-v1", "layout": "g2opose15", "image_size": [1000, 1000], "fps": 50,
        "frames": truth.iter().map(|p| {
            let p2 = pipeline::observe(&camera(), &p.positions_m);
            Value::Array(p2.joints.iter().map(|k| k.map_or(json!([0, 0, 0]), |k| json!([k.pixel().x, k.pixel().y, 0.9]))).collect())
        }).collect::<Vec<_>>(),
    });
    let input = dir.join("own.json");
    write(&input, &own);
    let camera_file = dir.join("camera.ron");
    std::fs::write(&camera_file, CAMERA_RON).unwrap();
    (input, camera_file, truth, height)
}

/// `--camera-pitch` without `--camera-height` keeps the scale and places the
/// floor under the person at it: the camera height it implies is the true one
/// at the output's scale, the poses are those lifted without it, and the BVH
/// stands on that floor. With `--height` the implied height is in metres.
#[test]
fn camera_pitch_alone_places_the_floor_and_implies_the_camera_height() {
    let dir = scratch("camera-pitch");
    let (input, camera_file, _, height) = mounted_clip(&dir);
    let spine = pipeline::synthetic::LENGTHS_M[0];
    let lift = |extra: &[&str]| {
        let o = lift_with(&input, &camera_file, &[&["-q"], extra].concat());
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_slice::<Value>(&o.stdout).unwrap()
    };
    let plain = lift(&[]);
    let pitched = lift(&["--camera-pitch", "12", "--camera-roll", "2"]);
    let (a, b) = (one(&plain), one(&pitched));
    assert_eq!(b["scale"]["kind"], "supposed_depth");
    assert_eq!(b["bone_lengths_m"], a["bone_lengths_m"]);
    for f in [0, 150, 299] {
        assert_eq!(person_joints(a, f), person_joints(b, f));
    }
    let floor = &b["floor"];
    assert_eq!(floor["camera_height_source"], "implied");
    let implied = floor["camera_height_m"].as_f64().unwrap();
    // The output is at the supposed depth's scale: the implied height is the
    // true one at that scale, within the 5 % that `--camera-height` holds the
    // size to above (3.6 % when written).
    let at_scale = height * b["bone_lengths_m"][0].as_f64().unwrap() / spine;
    assert!((implied / at_scale - 1.0).abs() < 0.05, "{implied} m against {at_scale}");
    // With the person's height the scale is the height's, and so is the floor's.
    let tall = lift(&["--height", "1.8", "--camera-pitch", "12", "--camera-roll", "2"]);
    let c = one(&tall);
    assert_eq!(c["scale"]["kind"], "height");
    let k = c["bone_lengths_m"][0].as_f64().unwrap() / b["bone_lengths_m"][0].as_f64().unwrap();
    let implied_tall = c["floor"]["camera_height_m"].as_f64().unwrap();
    assert!((implied_tall - k * implied).abs() < 1e-9 * implied_tall);
    // The BVH stands on the implied floor: Y up from it, the origin under the camera.
    let up = pipeline::scene::mounting_up(12.0, 2.0).into_inner();
    let (x, z) = {
        let x = (Vector3::x() - up * up.x).normalize();
        (x, x.cross(&up))
    };
    let bvh = dir.join("pitched.bvh");
    let o = lift_with(
        &input,
        &camera_file,
        &["-q", "--camera-pitch", "12", "--camera-roll", "2", "-o", bvh.to_str().unwrap()],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let world_to_camera = |w: Vector3<f64>| x * w.x + up * w.y + z * w.z - up * implied;
    let worst = bvh_round_trip(&std::fs::read(&bvh).unwrap(), &pitched, &world_to_camera);
    assert!(worst < 1e-4, "BVH joints {worst} m from the JSON's");
    // A stream's header carries the warm-up's floor the same way.
    let lines = jsonl_lines(&read_json(&input));
    let o = run_with_stdin(
        &[
            "lift",
            "-q",
            "-i",
            "-",
            "-c",
            camera_file.to_str().unwrap(),
            "--to",
            "jsonl",
            "--camera-pitch",
            "12",
            "--camera-roll",
            "2",
        ],
        &lines,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let header: Value =
        serde_json::from_str(String::from_utf8(o.stdout).unwrap().lines().next().unwrap()).unwrap();
    assert_eq!(header["scale"]["kind"], "supposed_depth");
    assert_eq!(header["floor"]["camera_height_source"], "implied");
    let streamed = header["floor"]["camera_height_m"].as_f64().unwrap();
    let at_scale = height * header["bone_lengths_m"][0].as_f64().unwrap() / spine;
    assert!((streamed / at_scale - 1.0).abs() < 0.05, "{streamed} m against {at_scale}");
    // Several views have their world from their extrinsics.
    let out = dir.join("out.json");
    let (i, c) = (input.to_str().unwrap(), camera_file.to_str().unwrap());
    rejects(
        &[
            "lift",
            "-i",
            i,
            "-i",
            i,
            "-c",
            c,
            "-c",
            c,
            "-o",
            out.to_str().unwrap(),
            "--camera-pitch",
            "10",
        ],
        &out,
        "--camera-pitch applies to one view",
        2,
    );
}

#[test]
fn real_h36m_detections_take_their_scale_from_the_camera_mounting() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/h36m");
    let file = data.join("detections/S1_Directions_1.54138969.sh2d.json");
    if !file.exists() {
        eprintln!("skipped: {} is absent", file.display());
        return;
    }
    // The camera's mounting from its extrinsics: the world's up (+z) in the
    // camera frame, and the camera centre's height above the floor (z = 0).
    let cameras = read_json(&data.join("cameras.json"));
    let e = cameras["extrinsics"]["S1"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["camera_id"] == "54138969")
        .unwrap();
    let m = |v: &Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .flat_map(|x| {
                x.as_array().map_or_else(
                    || vec![x.as_f64().unwrap()],
                    |r| r.iter().map(|y| y.as_f64().unwrap()).collect(),
                )
            })
            .collect()
    };
    let (r, t) = (m(&e["R"]), m(&e["t_mm"]));
    let up = Vector3::new(r[2], r[5], r[8]);
    let height = -up.dot(&Vector3::new(t[0], t[1], t[2])) / 1000.0;
    let pitch = (-up.z).asin().to_degrees();
    let roll = up.x.atan2(-up.y).to_degrees();
    // The true Waist depth in this camera, from the motion capture.
    let truth = read_json(&data.join("S1_Directions_1.json"));
    let p = m(&truth["positions_mm"]);
    let mut depth: Vec<f64> = p
        .chunks(17 * 3)
        .map(|f| (r[6] * f[0] + r[7] * f[1] + r[8] * f[2] + t[2]) / 1000.0)
        .collect();
    depth.sort_by(f64::total_cmp);
    let true_depth = depth[depth.len() / 2];
    let dir = scratch("h36m-mounting");
    let out = dir.join("s1.json");
    let lifted_depth = |pitch: f64| {
        let (h, p, rl) = (format!("{height}"), format!("{pitch}"), format!("{roll}"));
        let args = [
            "lift",
            "-q",
            "-i",
            file.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--camera-height",
            &h,
            "--camera-pitch",
            &p,
            "--camera-roll",
            &rl,
        ];
        let o = run(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let v = read_json(&out);
        assert_eq!(one(&v)["scale"]["kind"], "camera_height");
        let mut z: Vec<f64> = one(&v)["frames"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|f| f["joints_m"][0][2].as_f64())
            .collect();
        z.sort_by(f64::total_cmp);
        z[z.len() / 2] / true_depth
    };
    // The real detections at the true mounting: within 4 % of the true depth
    // (1.6 % when written; docs/pipeline.md).
    let k = lifted_depth(pitch);
    assert!((k - 1.0).abs() < 0.04, "depth ratio {k} at pitch {pitch}");
    // Five degrees of pitch off move it by more than 20 %: why the pitch is
    // given, not estimated from the clip.
    let off = lifted_depth(pitch - 5.0);
    assert!(off > 1.2, "depth ratio {off} at pitch {}", pitch - 5.0);
}

/// Nine people at 6, 9 and 12 m, one floor, a level camera: `--camera-height`
/// puts each of them at their own true depth, where the supposed depth puts
/// everyone at about 5 m.
#[test]
fn a_crowd_on_one_floor_comes_out_at_its_true_depths() {
    let dir = scratch("crowd-floor");
    const FRAMES: usize = 90;
    let (input, camera, truth) = crowd_clip(&dir, FRAMES);
    // The camera's height above the synthetic floor, as the lifter defines it
    // (the people are the same body, the Waist 0.3 m below the camera).
    let up = pipeline::scene::mounting_up(0.0, 0.0);
    let poses: Vec<skeleton::Pose3> = (0..FRAMES)
        .map(|t| {
            let pose = pipeline::synthetic::frame(t, 5.0);
            let w = pose.get(Joint::Waist).coords;
            skeleton::Pose3 {
                positions_m: pose.positions_m.map(|q| q - w + Vector3::new(0.0, 0.3, 6.0)),
            }
        })
        .collect();
    let height = pipeline::scene::floor_under(
        poses.iter().map(|p| (p, [true, true])),
        up,
        pipeline::synthetic::LENGTHS_M[0],
    )
    .unwrap()
    .camera_height();
    let out = dir.join("crowd.json");
    let h = format!("{height}");
    let o = lift_with(
        &input,
        &camera,
        &["-q", "--camera-height", &h, "--camera-pitch", "0", "-o", out.to_str().unwrap()],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v = read_json(&out);
    let people = v["people"].as_array().unwrap();
    assert_eq!(people.len(), 9);
    for person in people {
        assert_eq!(person["scale"]["kind"], "camera_height");
        let frames = person["frames"].as_array().unwrap();
        let first = frames.iter().position(|f| !f["gap"].as_bool().unwrap()).unwrap();
        let whose =
            crowd_person(&truth, &frames[first], first).expect("every lifted person is a true one");
        let true_depth = 6.0 + 3.0 * (whose / 3) as f64 + if whose % 3 == 2 { 0.5 } else { 0.0 };
        let mut z: Vec<f64> = frames.iter().filter_map(|f| f["joints_m"][0][2].as_f64()).collect();
        z.sort_by(f64::total_cmp);
        let lifted = z[z.len() / 2];
        // 0.2-4.8 % near when written.
        assert!(
            (lifted / true_depth - 1.0).abs() < 0.06,
            "person {whose}: Waist at {lifted:.2} m, truly {true_depth} m"
        );
    }
}

/// Whether a lifted frame's right ankle lies nearer the camera than its knee
/// along its ray.
fn right_ankle_nearer(frame: &Value) -> bool {
    let j = |joint: Joint| {
        let p = &frame["joints_m"][joint.index()];
        nalgebra::Vector3::new(
            p[0].as_f64().unwrap(),
            p[1].as_f64().unwrap(),
            p[2].as_f64().unwrap(),
        )
    };
    let (a, k) = (j(Joint::RightAnkle), j(Joint::RightKnee));
    (a - k).dot(&a.normalize()) < 0.0
}

/// A person sitting on the floor with a shin along it towards the camera
/// (`pipeline::synthetic::seated_on_floor`), as a file of model keypoints:
/// the ankle rule alone puts that ankle on its deeper side, under the floor;
/// the default's floor brings it back, marks the frames and says so.
#[test]
fn an_ankle_under_the_floor_comes_back_above_it() {
    let dir = scratch("seated");
    let truth: Vec<_> = (0..60).map(|i| pipeline::synthetic::seated_on_floor(i, 20.0)).collect();
    let input = dir.join("seated.json");
    let frames: Vec<Value> = truth
        .iter()
        .map(|p| {
            let pose = pipeline::observe(&camera(), &p.positions_m);
            Value::Array(keypoints(Layout::Model15, &pose).iter().map(|k| json!(k)).collect())
        })
        .collect();
    write(
        &input,
        &json!({"format": "g2opose-keypoints-v1", "layout": "g2opose15", "frames": frames}),
    );
    let camera = dir.join("camera.ron");
    std::fs::write(&camera, CAMERA_RON).unwrap();
    let off = dir.join("off.ron");
    std::fs::write(&off, "(floor_ankles_pitch_deg: None)").unwrap();
    // The share of frames whose right ankle lies nearer than its knee along
    // its ray, as the truth's does, and of frames marked as moved.
    let lift = |extra: &[&str]| {
        let out = dir.join("out.json");
        let o = run(&strs(&lift_args(&input, &camera, &out, extra)));
        assert!(o.status.success(), "{}", stderr(&o));
        let v = read_json(&out);
        check_lifted(&v, 60);
        let frames = one(&v)["frames"].as_array().unwrap().clone();
        let (mut nearer, mut marked) = (0, 0);
        for f in &frames {
            nearer += usize::from(right_ankle_nearer(f));
            let c = f["diagnostics"]["corrections"].as_array().cloned().unwrap_or_default();
            marked += usize::from(c.contains(&json!("right_ankle_floor")));
        }
        (nearer as f64 / 60.0, marked as f64 / 60.0, stderr(&o))
    };
    let (nearer, marked, notes) = lift(&[]);
    let (nearer_off, marked_off, _) = lift(&["--params", off.to_str().unwrap()]);
    assert!(nearer >= 0.9 && marked >= 0.5, "{nearer} {marked}");
    assert!(nearer_off <= 0.1 && marked_off == 0.0, "{nearer_off} {marked_off}");
    assert!(notes.contains("under the floor"), "{notes}");
    // As a stream: the floor under the frames so far, from the warm-up on.
    let file = json!({"format": "g2opose-keypoints-v1", "layout": "g2opose15", "frames": frames});
    let stream = |extra: &[&str]| {
        let args = [&["-q", "--fps", "25"], extra].concat();
        let (lines, _) = stream_lines(&camera, &args, &jsonl_lines(&file));
        assert_eq!(lines.len(), 61);
        let nearer = lines[1..].iter().filter(|f| right_ankle_nearer(f)).count();
        nearer as f64 / 60.0
    };
    let (on, off) = (stream(&[]), stream(&["--params", off.to_str().unwrap()]));
    assert!(on >= 0.8 && off <= 0.1, "{on} {off}");
}
