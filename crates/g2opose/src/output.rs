//! Writing lifted sequences: JSON, CSV and BVH, atomically.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
#[cfg(test)]
use skeleton::NUM_JOINTS;
use skeleton::{Joint, Pose3};

use crate::error::Error;
use crate::lift::{FloorInfo, Lifted};
use crate::people::LiftedClip;

/// An output format, chosen by the output file's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    /// The lifted file of everyone (`g2opose-lifted-v2`).
    Json,
    /// One row per person, frame and joint.
    Csv,
    /// Biovision hierarchy with rotations, one file per person.
    Bvh,
    /// JSON Lines, per person: its lifted fields without the frames as a line
    /// (`format: g2opose-lifted-jsonl-v1`, with `person`), then one frame per
    /// line (with `person`).
    Jsonl,
}

impl Kind {
    /// The kind for a path's extension.
    pub(crate) fn of(path: &Path) -> Result<Kind, Error> {
        let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
        match ext.as_deref() {
            Some("json") => Ok(Kind::Json),
            Some("csv") => Ok(Kind::Csv),
            Some("bvh") => Ok(Kind::Bvh),
            Some("jsonl") => Ok(Kind::Jsonl),
            _ => Err(Error::Usage(format!(
                "{}: unknown output type; use a .json, .jsonl, .csv or .bvh file name",
                path.display()
            ))),
        }
    }
}

/// Renders `clip` as `kind`: one text, or for BVH of several people one text
/// per person, each with its id.
pub(crate) fn render(clip: &LiftedClip, kind: Kind) -> Result<Vec<(Option<i64>, String)>, Error> {
    let one = |text| Ok(vec![(None, text)]);
    match kind {
        Kind::Json => one(serde_json::to_string_pretty(clip)
            .map(|mut s| {
                s.push('\n');
                s
            })
            .map_err(|e| Error::Usage(format!("cannot serialize the result: {e}")))?),
        Kind::Csv => one(csv(clip)),
        Kind::Bvh if clip.people.len() == 1 => one(bvh(&clip.person(0))?),
        Kind::Bvh => (0..clip.people.len())
            .map(|k| Ok((Some(clip.people[k].id), bvh(&clip.person(k))?)))
            .collect(),
        Kind::Jsonl => {
            let mut out = String::new();
            for k in 0..clip.people.len() {
                out += &jsonl(&clip.person(k), clip.people[k].id)?;
            }
            one(out)
        }
    }
}

/// `dir/name.bvh` tagged `p3` is `dir/name.p3.bvh`: one file of several, for a
/// person (`pID`) or a view (its name).
pub(crate) fn tagged_path(path: &Path, tag: &str) -> PathBuf {
    let stem = path.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let ext = path.extension().map_or_else(String::new, |e| e.to_string_lossy().into_owned());
    path.with_file_name(format!("{stem}.{tag}.{ext}"))
}

/// A header line (the lifted file without its frames), then one line per
/// frame, each with the person's id.
fn jsonl(lifted: &Lifted, person: i64) -> Result<String, Error> {
    let bad = |e: serde_json::Error| Error::Usage(format!("cannot serialize the result: {e}"));
    let mut header = serde_json::to_value(lifted).map_err(bad)?;
    if let Some(map) = header.as_object_mut() {
        map.remove("frames");
        map.insert("format".into(), crate::stream::STREAM_FORMAT.into());
        map.insert("person".into(), person.into());
    }
    let mut out = serde_json::to_string(&header).map_err(bad)?;
    out.push('\n');
    for f in &lifted.frames {
        let mut line = serde_json::to_value(f).map_err(bad)?;
        if let Some(map) = line.as_object_mut() {
            map.insert("person".into(), person.into());
        }
        out += &serde_json::to_string(&line).map_err(bad)?;
        out.push('\n');
    }
    Ok(out)
}

/// Refuses an output path that is the input file, or lies inside the input
/// directory (an OpenPose folder), before anything is read or written: the
/// user's detections are never overwritten. Paths are compared after resolving
/// links and `..`; an output that does not exist yet is resolved by its folder.
pub(crate) fn refuse_overwriting_input(output: &Path, input: &Path) -> Result<(), Error> {
    let Ok(input) = std::fs::canonicalize(input) else { return Ok(()) };
    let resolved = std::fs::canonicalize(output).ok().or_else(|| {
        let dir = match output.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        Some(std::fs::canonicalize(dir).ok()?.join(output.file_name()?))
    });
    let Some(out) = resolved else { return Ok(()) };
    if out == input {
        return Err(Error::Usage(format!(
            "{}: the output is the input file; give another --output (the input is untouched)",
            output.display()
        )));
    }
    if input.is_dir() && out.starts_with(&input) {
        return Err(Error::Usage(format!(
            "{}: the output lies inside the input directory {}; write it elsewhere (the input is untouched)",
            output.display(),
            input.display()
        )));
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically: a temporary file in the same
/// directory, flushed and renamed over `path`. On failure nothing is left
/// behind and an existing `path` is untouched.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let err = |source| Error::Output { path: path.to_path_buf(), source };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path.file_name().ok_or_else(|| {
        err(std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file name"))
    })?;
    let tmp = dir.join(format!(".{}.{}.tmp", name.to_string_lossy(), std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(err(e));
    }
    Ok(())
}

/// The CSV header: [`csv`] writes one row per person, frame and joint.
const CSV_HEADER: &str = "person,frame,name,joint,x_m,y_m,z_m,u_px,v_px,confidence,gap";

/// One row per person, frame and joint ([`CSV_HEADER`]). `name` is the input's
/// name for the frame (an OpenPose file, a COCO image id; empty where the
/// input has none), quoted as RFC 4180 quotes a field where it holds a comma,
/// a quote or a line break. Coordinates are empty for a gap and pixels empty
/// for an undetected joint.
fn csv(clip: &LiftedClip) -> String {
    let mut s = format!("{CSV_HEADER}\n");
    for (f, person) in clip.people.iter().flat_map(|p| p.frames.iter().map(move |f| (f, p.id))) {
        let frame_name = csv_field(f.name.as_deref().unwrap_or(""));
        for (j, name) in clip.joints.iter().enumerate() {
            let _ = write!(s, "{person},{},{frame_name},{name},", f.index);
            match &f.joints_m {
                Some(p) => {
                    let _ = write!(s, "{:.6},{:.6},{:.6},", p[j][0], p[j][1], p[j][2]);
                }
                None => s.push_str(",,,"),
            }
            match f.keypoints_px[j] {
                Some([u, v, c]) => {
                    let _ = write!(s, "{u:.2},{v:.2},{c:.4},");
                }
                None => s.push_str(",,0,"),
            }
            s.push_str(if f.gap { "1\n" } else { "0\n" });
        }
    }
    s
}

/// `text` as one CSV field: as it is, or quoted with its quotes doubled where
/// it holds a comma, a quote or a line break.
fn csv_field(text: &str) -> std::borrow::Cow<'_, str> {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\"")).into()
    } else {
        text.into()
    }
}

/// A node of the BVH hierarchy: a model joint, or a zero-offset helper at its
/// parent's position that carries one bone's own rotation.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Node {
    /// The name written.
    pub(crate) name: &'static str,
    /// The parent node's index (`None` for the root).
    pub(crate) parent: Option<usize>,
    /// The model joint at the node's position.
    pub(crate) joint: Joint,
    /// Rest offset from the parent, as a unit direction times the bone length
    /// of `joint` (zero for helpers and the root).
    pub(crate) rest: Vector3<f64>,
}

/// The hierarchy. The Waist (root) and the Neck carry the body's and the
/// shoulders' orientation; every bone leaving them hangs from a helper
/// (`Spine`, `LeftPelvis`, ...) with its own rotation, so that every joint
/// position is reproduced exactly and not only in a least-squares sense. The
/// rest pose is a T-pose facing +Z with +Y up: the subject's left is +X.
pub(crate) fn hierarchy(lengths: &[f64]) -> Vec<Node> {
    use Joint::*;
    let len = |j: Joint| j.bone().map_or(0.0, |b| lengths[b.index()]);
    let (up, down, left, right) = (Vector3::y(), -Vector3::y(), Vector3::x(), -Vector3::x());
    // (name, parent name, joint, direction; zero for a helper)
    let spec: [(&'static str, Option<&'static str>, Joint, Vector3<f64>); 21] = [
        ("Waist", None, Waist, Vector3::zeros()),
        ("Spine", Some("Waist"), Waist, Vector3::zeros()),
        ("Neck", Some("Spine"), Neck, up),
        ("Cervical", Some("Neck"), Neck, Vector3::zeros()),
        ("Head", Some("Cervical"), Head, up),
        ("LeftClavicle", Some("Neck"), Neck, Vector3::zeros()),
        ("LeftShoulder", Some("LeftClavicle"), LeftShoulder, left),
        ("LeftElbow", Some("LeftShoulder"), LeftElbow, left),
        ("LeftWrist", Some("LeftElbow"), LeftWrist, left),
        ("RightClavicle", Some("Neck"), Neck, Vector3::zeros()),
        ("RightShoulder", Some("RightClavicle"), RightShoulder, right),
        ("RightElbow", Some("RightShoulder"), RightElbow, right),
        ("RightWrist", Some("RightElbow"), RightWrist, right),
        ("LeftPelvis", Some("Waist"), Waist, Vector3::zeros()),
        ("LeftHip", Some("LeftPelvis"), LeftHip, left),
        ("LeftKnee", Some("LeftHip"), LeftKnee, down),
        ("LeftAnkle", Some("LeftKnee"), LeftAnkle, down),
        ("RightPelvis", Some("Waist"), Waist, Vector3::zeros()),
        ("RightHip", Some("RightPelvis"), RightHip, right),
        ("RightKnee", Some("RightHip"), RightKnee, down),
        ("RightAnkle", Some("RightKnee"), RightAnkle, down),
    ];
    spec.iter()
        .map(|&(name, parent, joint, dir)| Node {
            name,
            parent: parent.and_then(|p| spec.iter().position(|s| s.0 == p)),
            joint,
            rest: dir * len(joint),
        })
        .collect()
}

/// The BVH world (Y up) against the camera frame (x right, y down, z
/// forward): `world = rotation (camera - origin)`.
///
/// Without a floor it is the camera frame turned half a turn about its x
/// axis, so a person standing in front of a level camera stands up and faces
/// +Z. With the floor of `--camera-height` it is the floor's: Y its up, X the
/// camera's right along the floor, Z their cross product (towards the camera,
/// level), and the origin on the floor under the camera, so that the person
/// stands on Y = 0 however the camera is pitched or rolled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct World {
    rotation: Rotation3<f64>,
    origin: Vector3<f64>,
}

impl World {
    /// The half turn about x, for no floor.
    const CAMERA: World = World {
        rotation: Rotation3::from_matrix_unchecked(Matrix3::new(
            1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0,
        )),
        origin: Vector3::new(0.0, 0.0, 0.0),
    };

    /// The world of a lifted person: its floor's, if it has one.
    pub(crate) fn of(floor: Option<&FloorInfo>) -> World {
        let Some(f) = floor else { return World::CAMERA };
        let Some(up) = Vector3::from(f.up).try_normalize(1e-12) else { return World::CAMERA };
        // The camera's right along the floor; a camera looking straight down
        // has none, and keeps the camera's world.
        let Some(x) = (Vector3::x() - up * up.x).try_normalize(1e-6) else {
            return World::CAMERA;
        };
        let z = x.cross(&up);
        World {
            rotation: Rotation3::from_matrix_unchecked(Matrix3::from_rows(&[
                x.transpose(),
                up.transpose(),
                z.transpose(),
            ])),
            origin: -up * f.camera_height_m,
        }
    }

    /// A camera-frame point in the world.
    pub(crate) fn in_world(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * (v - self.origin)
    }

    /// A world point in the camera frame.
    #[cfg(test)]
    pub(crate) fn in_camera(&self, w: &Vector3<f64>) -> Vector3<f64> {
        self.rotation.inverse() * w + self.origin
    }
}

/// The rotation whose columns are the frame `(left, up, left x up)` built
/// from an up and a left vector: the orientation of a body part that is
/// upright and faces +Z at rest. Identity when the vectors are degenerate.
fn triad(up: &Vector3<f64>, left: &Vector3<f64>) -> Rotation3<f64> {
    let Some(y) = up.try_normalize(1e-12) else { return Rotation3::identity() };
    let Some(x) = (left - y * left.dot(&y)).try_normalize(1e-12) else {
        return Rotation3::identity();
    };
    Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, x.cross(&y)]))
}

/// The smallest rotation taking direction `from` to direction `to`.
fn swing(from: &Vector3<f64>, to: &Vector3<f64>) -> Rotation3<f64> {
    match (Unit::try_new(*from, 1e-12), Unit::try_new(*to, 1e-12)) {
        (Some(a), Some(b)) => Rotation3::rotation_between(&a.into_inner(), &b.into_inner())
            .unwrap_or_else(|| {
                // Opposite directions: half a turn about any perpendicular axis.
                let axis = a
                    .cross(&Vector3::x())
                    .try_normalize(1e-6)
                    .unwrap_or_else(|| a.cross(&Vector3::y()).normalize());
                Rotation3::from_axis_angle(&Unit::new_unchecked(axis), std::f64::consts::PI)
            }),
        _ => Rotation3::identity(),
    }
}

/// The nodes whose parent is node `i`, in order.
fn children(nodes: &[Node], i: usize) -> impl Iterator<Item = usize> + '_ {
    (0..nodes.len()).filter(move |&c| nodes[c].parent == Some(i))
}

/// Per node, the local rotation that poses `pose` (camera frame) on the rest
/// skeleton of `nodes` in `world`; also the root position there.
pub(crate) fn pose_rotations(
    nodes: &[Node],
    pose: &Pose3,
    world: &World,
) -> (Vector3<f64>, Vec<Rotation3<f64>>) {
    use Joint::*;
    let p = |j: Joint| world.in_world(&pose.get(j).coords);
    let mut global = vec![Rotation3::identity(); nodes.len()];
    let mut local = vec![Rotation3::identity(); nodes.len()];
    for (i, node) in nodes.iter().enumerate() {
        let parent = node.parent.map_or(Rotation3::identity(), |q| global[q]);
        let mut kids = children(nodes, i);
        let g = match node.name {
            "Waist" => triad(&(p(Neck) - p(Waist)), &(p(LeftHip) - p(RightHip))),
            "Neck" => triad(&(p(Head) - p(Neck)), &(p(LeftShoulder) - p(RightShoulder))),
            _ => match (kids.next(), kids.next()) {
                (Some(c), None) => {
                    let child = &nodes[c];
                    let from = parent * child.rest;
                    swing(&from, &(p(child.joint) - p(node.joint))) * parent
                }
                _ => parent,
            },
        };
        global[i] = g;
        local[i] = parent.inverse() * g;
    }
    (p(Waist), local)
}

/// BVH: the hierarchy of [`hierarchy`] at the lifted bone lengths, in metres,
/// in a Y-up [`World`] (the floor's, with `--camera-height`), with `ZYX` Euler
/// channels (`R = Rz Ry Rx`). A gap repeats the pose before it (or the first
/// pose, for gaps at the start).
fn bvh(lifted: &Lifted) -> Result<String, Error> {
    let nodes = hierarchy(&lifted.bone_lengths_m);
    let world = World::of(lifted.floor.as_ref());
    let poses: Vec<Option<Pose3>> = lifted.frames.iter().map(|f| f.pose()).collect();
    let first = poses
        .iter()
        .flatten()
        .next()
        .copied()
        .ok_or_else(|| Error::Usage("no frame has a pose: nothing to write as BVH".into()))?;
    let mut s = String::from("HIERARCHY\n");
    write_node(&mut s, &nodes, 0, 0);
    let fps = lifted.fps.unwrap_or(30.0);
    let _ = write!(s, "MOTION\nFrames: {}\nFrame Time: {:.6}\n", poses.len(), 1.0 / fps);
    let mut last = first;
    for pose in &poses {
        let pose = pose.unwrap_or(last);
        last = pose;
        let (root, rotations) = pose_rotations(&nodes, &pose, &world);
        let _ = write!(s, "{:.6} {:.6} {:.6}", root.x, root.y, root.z);
        for r in &rotations {
            let (x, y, z) = r.euler_angles();
            let _ = write!(s, " {:.5} {:.5} {:.5}", z.to_degrees(), y.to_degrees(), x.to_degrees());
        }
        s.push('\n');
    }
    Ok(s)
}

fn write_node(s: &mut String, nodes: &[Node], i: usize, depth: usize) {
    let pad = "  ".repeat(depth);
    let n = &nodes[i];
    let kind = if n.parent.is_none() { "ROOT" } else { "JOINT" };
    let _ = writeln!(s, "{pad}{kind} {}\n{pad}{{", n.name);
    let _ = writeln!(s, "{pad}  OFFSET {:.6} {:.6} {:.6}", n.rest.x, n.rest.y, n.rest.z);
    if n.parent.is_none() {
        let _ = writeln!(
            s,
            "{pad}  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation"
        );
    } else {
        let _ = writeln!(s, "{pad}  CHANNELS 3 Zrotation Yrotation Xrotation");
    }
    if children(nodes, i).next().is_none() {
        // A short end segment along the bone, so viewers draw the last bone.
        let end = n.rest.try_normalize(1e-12).unwrap_or_else(Vector3::y) * 0.05;
        let _ = writeln!(
            s,
            "{pad}  End Site\n{pad}  {{\n{pad}    OFFSET {:.6} {:.6} {:.6}\n{pad}  }}",
            end.x, end.y, end.z
        );
    }
    for c in children(nodes, i) {
        write_node(s, nodes, c, depth + 1);
    }
    let _ = writeln!(s, "{pad}}}");
}

/// Forward kinematics of [`hierarchy`] from a root position and local
/// rotations in `world`: the model joints' positions in the camera frame.
#[cfg(test)]
pub(crate) fn forward(
    nodes: &[Node],
    root: &Vector3<f64>,
    local: &[Rotation3<f64>],
    world: &World,
) -> [Vector3<f64>; NUM_JOINTS] {
    let mut global = vec![Rotation3::identity(); nodes.len()];
    let mut position = vec![Vector3::zeros(); nodes.len()];
    let mut out = [Vector3::zeros(); NUM_JOINTS];
    for (i, n) in nodes.iter().enumerate() {
        let (g, p) = match n.parent {
            None => (local[i], *root),
            Some(q) => (global[q] * local[i], position[q] + global[q] * n.rest),
        };
        global[i] = g;
        position[i] = p;
        out[n.joint.index()] = world.in_camera(&p);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lift::{HeightSource, Mounting};
    use proptest::prelude::*;

    /// A pose with the given bone lengths and random bone directions.
    fn random_pose(lengths: &[f64], dirs: &[[f64; 3]]) -> Pose3 {
        let mut p = [nalgebra::Point3::new(0.1, -0.2, 5.0); NUM_JOINTS];
        for j in &Joint::ALL[1..] {
            let b = j.bone().unwrap().index();
            let d = Vector3::from(dirs[b]).try_normalize(1e-6).unwrap_or_else(Vector3::x);
            p[j.index()] = p[j.parent().unwrap().index()] + d * lengths[b];
        }
        Pose3 { positions_m: p }
    }

    proptest! {
        /// With the rest skeleton's own bone lengths, the rotations pose it
        /// exactly: forward kinematics gives back every joint.
        #[test]
        fn rotations_reproduce_any_pose_of_the_skeleton(
            lengths in proptest::collection::vec(0.05f64..0.6, 14),
            dirs in proptest::collection::vec(proptest::array::uniform3(-1.0f64..1.0), 14),
            on_floor in proptest::bool::ANY,
            pitch in -60.0f64..60.0,
            height in 0.3f64..10.0,
        ) {
            let nodes = hierarchy(&lengths);
            let pose = random_pose(&lengths, &dirs);
            // In the camera's world, and in a floor's of any mounting.
            let floor = FloorInfo::new(Mounting { height_m: Some(height), pitch_deg: pitch, roll_deg: 0.0 }, height, HeightSource::Given);
            let world = if on_floor { World::of(Some(&floor)) } else { World::of(None) };
            let (root, local) = pose_rotations(&nodes, &pose, &world);
            let back = forward(&nodes, &root, &local, &world);
            for j in Joint::ALL {
                let e = (back[j.index()] - pose.get(j).coords).norm();
                prop_assert!(e < 1e-9, "{} off by {e}", j.name());
            }
            // And through the Euler angles that the file stores.
            let local: Vec<Rotation3<f64>> = local.iter().map(|r| {
                let (x, y, z) = r.euler_angles();
                Rotation3::from_euler_angles(x, y, z)
            }).collect();
            let back = forward(&nodes, &root, &local, &world);
            for j in Joint::ALL {
                prop_assert!((back[j.index()] - pose.get(j).coords).norm() < 1e-9);
            }
        }
    }

    proptest! {
        /// Any frame name, commas, quotes and line breaks included, reads back
        /// from its CSV field as itself, as one field, with an independent
        /// reader.
        #[test]
        fn any_frame_name_reads_back_from_its_csv_field(name in "[ -~\r\n\t\u{e9}\u{4e2d}]{0,24}") {
            let line = format!("0,{},Waist\n", csv_field(&name));
            let mut reader = csv::ReaderBuilder::new().has_headers(false).from_reader(line.as_bytes());
            let rows: Vec<csv::StringRecord> = reader.records().collect::<Result<_, _>>().unwrap();
            prop_assert_eq!(rows.len(), 1);
            prop_assert_eq!(rows[0].len(), 3);
            prop_assert_eq!(&rows[0][1], name.as_str());
            prop_assert_eq!(&rows[0][2], "Waist");
        }
    }

    #[test]
    fn a_floors_world_has_the_floor_at_y_zero_under_the_camera() {
        for (pitch, roll) in [(0.0, 0.0), (12.0, 2.0), (-20.0, -5.0), (45.0, 10.0)] {
            let up = pipeline::scene::mounting_up(pitch, roll).into_inner();
            let floor = FloorInfo::new(
                Mounting { height_m: Some(1.7), pitch_deg: pitch, roll_deg: roll },
                1.7,
                HeightSource::Given,
            );
            let w = World::of(Some(&floor));
            // The camera 1.7 m up; any floor point at Y = 0; the floor's up is +Y.
            assert!((w.in_world(&Vector3::zeros()) - Vector3::new(0.0, 1.7, 0.0)).norm() < 1e-12);
            let along =
                (Vector3::new(0.3, 0.0, 1.0) - up * up.dot(&Vector3::new(0.3, 0.0, 1.0))) * 4.0;
            assert!(w.in_world(&(along - up * 1.7)).y.abs() < 1e-12);
            assert!(
                (w.in_world(&up) - w.in_world(&Vector3::zeros()) - Vector3::y()).norm() < 1e-12
            );
            // The camera looks towards -Z and its right stays +X, level.
            let ahead = w.in_world(&Vector3::z()) - w.in_world(&Vector3::zeros());
            assert!(ahead.z < 0.0);
            let right = w.in_world(&Vector3::x()) - w.in_world(&Vector3::zeros());
            assert!(right.x > 0.0 && right.z.abs() < 1e-12);
            let p = Vector3::new(0.4, -0.2, 5.0);
            assert!((w.in_camera(&w.in_world(&p)) - p).norm() < 1e-12);
        }
        // A level camera's floor world is the camera's, raised by its height.
        let level = FloorInfo::new(
            Mounting { height_m: None, pitch_deg: 0.0, roll_deg: 0.0 },
            2.0,
            HeightSource::Implied,
        );
        let p = Vector3::new(0.4, -0.2, 5.0);
        let lifted = World::of(None).in_world(&p) + Vector3::new(0.0, 2.0, 0.0);
        assert!((World::of(Some(&level)).in_world(&p) - lifted).norm() < 1e-12);
    }

    #[test]
    fn the_rest_pose_is_an_upright_t_pose() {
        let lengths = [0.5; 14];
        let nodes = hierarchy(&lengths);
        assert_eq!(nodes.len(), 21);
        let find = |n: &str| nodes.iter().find(|x| x.name == n).unwrap();
        assert!(find("Neck").rest.y > 0.0 && find("LeftKnee").rest.y < 0.0);
        assert!(find("LeftShoulder").rest.x > 0.0 && find("RightShoulder").rest.x < 0.0);
        // Every model joint appears once as a non-helper node.
        for j in Joint::ALL {
            assert_eq!(nodes.iter().filter(|n| n.name == j.name()).count(), 1, "{}", j.name());
        }
    }

    #[test]
    fn output_kinds_follow_the_extension() {
        assert_eq!(Kind::of(Path::new("a/b.JSON")).unwrap(), Kind::Json);
        assert_eq!(Kind::of(Path::new("b.csv")).unwrap(), Kind::Csv);
        assert_eq!(Kind::of(Path::new("b.bvh")).unwrap(), Kind::Bvh);
        assert!(Kind::of(Path::new("b.txt")).is_err());
        assert!(Kind::of(Path::new("b")).is_err());
    }

    #[test]
    fn atomic_writes_replace_whole_files_and_leave_nothing_on_failure() {
        let dir = std::env::temp_dir().join(format!("g2opose-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("x.json");
        write_atomic(&p, b"first").unwrap();
        write_atomic(&p, b"second").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"second");
        // A directory in the way: the rename fails, the temporary file goes.
        let blocked = dir.join("blocked");
        std::fs::create_dir_all(blocked.join("inside")).unwrap();
        assert!(write_atomic(&blocked, b"x").is_err());
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
            .collect();
        assert!(left.is_empty(), "{left:?}");
    }
}
