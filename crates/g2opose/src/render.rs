//! Pictures of a lifted frame, like the paper's Figure 15: the 2D keypoints,
//! the 3D pose seen from the camera, and the 3D pose seen from the side.
//! SVG is written as text; PNG is drawn with tiny-skia (without the labels:
//! tiny-skia has no text).

use std::fmt::Write as _;
use std::path::Path;

use camera::Camera;
use nalgebra::{Point2, Point3, Vector3};
use skeleton::{Bone, Joint, Pose2, Pose3};

use crate::error::Error;
use crate::lift::FloorInfo;
use crate::output::World;

/// An RGB colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Rgb(pub(crate) u8, pub(crate) u8, pub(crate) u8);

const LEFT: Rgb = Rgb(31, 119, 180);
const RIGHT: Rgb = Rgb(214, 39, 40);
const CENTRE: Rgb = Rgb(60, 60, 60);
const INPUT: Rgb = Rgb(170, 170, 170);
const FRAME: Rgb = Rgb(200, 200, 200);
const FLOOR: Rgb = Rgb(120, 150, 90);

/// Something to draw, in picture pixels.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Item {
    /// A line segment.
    Line { a: Point2<f64>, b: Point2<f64>, colour: Rgb, width: f64 },
    /// A filled disc.
    Disc { centre: Point2<f64>, radius: f64, colour: Rgb },
    /// A rectangle outline.
    Rect { min: Point2<f64>, max: Point2<f64>, colour: Rgb },
    /// A label (SVG only).
    Text { at: Point2<f64>, text: String, size: f64 },
}

/// A picture.
#[derive(Clone, Debug, Default)]
pub(crate) struct Scene {
    pub(crate) width: f64,
    pub(crate) height: f64,
    pub(crate) items: Vec<Item>,
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

impl Scene {
    /// The scene as an SVG document.
    pub(crate) fn to_svg(&self) -> String {
        let mut s = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w:.0}\" height=\"{h:.0}\" viewBox=\"0 0 {w:.0} {h:.0}\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
            w = self.width,
            h = self.height
        );
        let rgb = |c: Rgb| format!("rgb({},{},{})", c.0, c.1, c.2);
        for item in &self.items {
            let _ = match item {
                Item::Line { a, b, colour, width } => writeln!(
                    s,
                    "<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"{}\" stroke-width=\"{width:.1}\" stroke-linecap=\"round\"/>",
                    a.x,
                    a.y,
                    b.x,
                    b.y,
                    rgb(*colour)
                ),
                Item::Disc { centre, radius, colour } => writeln!(
                    s,
                    "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"{radius:.1}\" fill=\"{}\"/>",
                    centre.x,
                    centre.y,
                    rgb(*colour)
                ),
                Item::Rect { min, max, colour } => writeln!(
                    s,
                    "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" stroke=\"{}\"/>",
                    min.x,
                    min.y,
                    max.x - min.x,
                    max.y - min.y,
                    rgb(*colour)
                ),
                Item::Text { at, text, size } => writeln!(
                    s,
                    "<text x=\"{:.1}\" y=\"{:.1}\" font-family=\"sans-serif\" font-size=\"{size:.0}\">{}</text>",
                    at.x,
                    at.y,
                    escape(text)
                ),
            };
        }
        s.push_str("</svg>\n");
        s
    }

    /// The scene as PNG bytes.
    pub(crate) fn to_png(&self) -> Result<Vec<u8>, String> {
        use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Stroke, Transform};
        let mut pixmap = Pixmap::new(self.width.ceil() as u32, self.height.ceil() as u32)
            .ok_or("the picture has no pixels")?;
        pixmap.fill(Color::WHITE);
        let paint = |c: Rgb| {
            let mut p = Paint::default();
            p.set_color_rgba8(c.0, c.1, c.2, 255);
            p.anti_alias = true;
            p
        };
        for item in &self.items {
            match item {
                Item::Line { a, b, colour, width } => {
                    let mut pb = PathBuilder::new();
                    pb.move_to(a.x as f32, a.y as f32);
                    pb.line_to(b.x as f32, b.y as f32);
                    if let Some(path) = pb.finish() {
                        let stroke = Stroke {
                            width: *width as f32,
                            line_cap: tiny_skia::LineCap::Round,
                            ..Stroke::default()
                        };
                        pixmap.stroke_path(
                            &path,
                            &paint(*colour),
                            &stroke,
                            Transform::identity(),
                            None,
                        );
                    }
                }
                Item::Disc { centre, radius, colour } => {
                    if let Some(path) =
                        PathBuilder::from_circle(centre.x as f32, centre.y as f32, *radius as f32)
                    {
                        pixmap.fill_path(
                            &path,
                            &paint(*colour),
                            FillRule::Winding,
                            Transform::identity(),
                            None,
                        );
                    }
                }
                Item::Rect { min, max, colour } => {
                    if let Some(rect) = tiny_skia::Rect::from_ltrb(
                        min.x as f32,
                        min.y as f32,
                        max.x as f32,
                        max.y as f32,
                    ) {
                        let path = PathBuilder::from_rect(rect);
                        pixmap.stroke_path(
                            &path,
                            &paint(*colour),
                            &Stroke::default(),
                            Transform::identity(),
                            None,
                        );
                    }
                }
                Item::Text { .. } => {}
            }
        }
        pixmap.encode_png().map_err(|e| e.to_string())
    }
}

fn colour(joint: Joint) -> Rgb {
    match joint.name() {
        n if n.starts_with("Left") => LEFT,
        n if n.starts_with("Right") => RIGHT,
        _ => CENTRE,
    }
}

/// A panel: maps a source rectangle into a square-ish area of the picture.
struct Panel {
    origin: Point2<f64>,
    size: f64,
    min: Point2<f64>,
    scale: f64,
}

impl Panel {
    /// A panel at `origin` of side `size` showing `points` (with a margin),
    /// keeping the aspect ratio.
    fn fit(origin: Point2<f64>, size: f64, min: Point2<f64>, max: Point2<f64>) -> Panel {
        let extent = (max - min).max().max(1e-9);
        let scale = 0.9 * size / extent;
        let centre = nalgebra::center(&min, &max);
        let min = centre - Vector3::new(0.5 * size / scale, 0.5 * size / scale, 0.0).xy();
        Panel { origin, size, min, scale }
    }

    fn map(&self, p: &Point2<f64>) -> Point2<f64> {
        self.origin + (p - self.min) * self.scale
    }

    fn frame(&self, scene: &mut Scene, title: &str) {
        let max = self.origin + Vector3::new(self.size, self.size, 0.0).xy();
        scene.items.push(Item::Rect { min: self.origin, max, colour: FRAME });
        scene.items.push(Item::Text {
            at: self.origin + Vector3::new(8.0, 20.0, 0.0).xy(),
            text: title.to_string(),
            size: 15.0,
        });
    }

    fn skeleton(
        &self,
        scene: &mut Scene,
        points: &[Option<Point2<f64>>; 15],
        single: Option<Rgb>,
        width: f64,
    ) {
        for bone in Bone::all() {
            if let (Some(a), Some(b)) =
                (points[bone.parent().index()], points[bone.child().index()])
            {
                let c = single.unwrap_or_else(|| colour(bone.child()));
                scene.items.push(Item::Line { a: self.map(&a), b: self.map(&b), colour: c, width });
            }
        }
        for (j, p) in points.iter().enumerate() {
            if let (Some(p), Some(joint)) = (p, Joint::from_index(j)) {
                let c = single.unwrap_or_else(|| colour(joint));
                scene.items.push(Item::Disc { centre: self.map(p), radius: width, colour: c });
            }
        }
    }
}

fn bounds(points: impl Iterator<Item = Point2<f64>>) -> Option<(Point2<f64>, Point2<f64>)> {
    points.fold(None, |acc, p| match acc {
        None => Some((p, p)),
        Some((a, b)) => Some((a.inf(&p), b.sup(&p))),
    })
}

/// The three panels of one frame, with everyone in it: each person's input
/// keypoints and, where lifted, 3D pose; `floor`, the first person's floor
/// (`--camera-height`: `up . X = -camera_height_m`), drawn in the side view.
pub(crate) fn frame_scene(
    camera: &Camera,
    people: &[(Pose2, Option<Pose3>)],
    floor: Option<&FloorInfo>,
    title: &str,
) -> Scene {
    const SIZE: f64 = 400.0;
    let mut scene = Scene { width: 3.0 * SIZE + 40.0, height: SIZE + 50.0, items: Vec::new() };
    scene.items.push(Item::Text {
        at: Point2::new(10.0, 22.0),
        text: title.to_string(),
        size: 16.0,
    });
    let top = 40.0;
    type Joints2 = [Option<Point2<f64>>; 15];
    let inputs: Vec<Joints2> = people
        .iter()
        .map(|(k, _)| std::array::from_fn(|j| k.joints[j].map(|k| k.pixel())))
        .collect();
    let projections: Vec<Joints2> = people
        .iter()
        .map(|(_, pose)| {
            std::array::from_fn(|j| pose.and_then(|p| camera.project(&p.positions_m[j])))
        })
        .collect();
    // Panels 1 and 2 share the image region around the people.
    let region =
        bounds(inputs.iter().chain(&projections).flatten().flatten().copied()).unwrap_or((
            Point2::origin(),
            Point2::new(
                f64::from(camera.intrinsics().width()),
                f64::from(camera.intrinsics().height()),
            ),
        ));
    let p1 = Panel::fit(Point2::new(10.0, top), SIZE, region.0, region.1);
    p1.frame(&mut scene, "2D keypoints (input)");
    for input in &inputs {
        p1.skeleton(&mut scene, input, None, 3.0);
    }
    let p2 = Panel::fit(Point2::new(20.0 + SIZE, top), SIZE, region.0, region.1);
    p2.frame(&mut scene, "3D seen from the camera");
    for (input, projected) in inputs.iter().zip(&projections) {
        p2.skeleton(&mut scene, input, Some(INPUT), 2.0);
        p2.skeleton(&mut scene, projected, None, 3.0);
    }
    let p3_origin = Point2::new(30.0 + 2.0 * SIZE, top);
    let poses: Vec<&Pose3> = people.iter().filter_map(|(_, p)| p.as_ref()).collect();
    match poses.first() {
        Some(first) => {
            // Seen from the camera's left, a quarter turn about the vertical
            // through the first person's Waist: horizontal is depth (away from
            // the camera to the right), vertical is the camera's y, or with a
            // floor the height above it, so that the person stands upright on
            // a level floor line.
            let world = World::of(floor);
            let w = world.in_world(&first.get(Joint::Waist).coords);
            let sides: Vec<Joints2> = poses
                .iter()
                .map(|pose| {
                    std::array::from_fn(|j| Some(side_view(&pose.positions_m[j], &w, &world)))
                })
                .collect();
            let (mut min, mut max) = bounds(sides.iter().flatten().flatten().copied())
                .unwrap_or((Point2::origin(), Point2::new(1.0, 1.0)));
            // The floor in the view: world height 0, across the people's depth
            // and a third more either way.
            let line = floor.map(|_| {
                let pad = 0.3 * (max.x - min.x).max(0.5);
                (Point2::new(min.x - pad, w.y), Point2::new(max.x + pad, w.y))
            });
            if let Some((a, b)) = line {
                (min, max) = (min.inf(&a).inf(&b), max.sup(&a).sup(&b));
            }
            let p3 = Panel::fit(p3_origin, SIZE, min, max);
            p3.frame(
                &mut scene,
                if floor.is_some() {
                    "3D seen from the side, on its floor (depth to the right)"
                } else {
                    "3D seen from the side (depth to the right)"
                },
            );
            if let Some((a, b)) = line {
                let (a, b) = (p3.map(&a), p3.map(&b));
                scene.items.push(Item::Line { a, b, colour: FLOOR, width: 1.5 });
                scene.items.push(Item::Text {
                    at: a + Vector3::new(4.0, -6.0, 0.0).xy(),
                    text: "floor".into(),
                    size: 12.0,
                });
            }
            for side in &sides {
                p3.skeleton(&mut scene, side, None, 3.0);
            }
        }
        None => {
            let p3 = Panel::fit(p3_origin, SIZE, Point2::origin(), Point2::new(1.0, 1.0));
            p3.frame(&mut scene, "no 3D pose: a gap");
        }
    }
    scene
}

/// `p` (camera frame) seen from the side about `waist` (in `world`): depth
/// away from the camera to the right, and down the picture, the camera's `y`
/// in the camera's [`World`] or, in a floor's, the height above the floor.
fn side_view(p: &Point3<f64>, waist: &Vector3<f64>, world: &World) -> Point2<f64> {
    let a = world.in_world(&p.coords);
    Point2::new(waist.z - a.z, waist.y - a.y)
}

/// A picture type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Picture {
    /// SVG text.
    Svg,
    /// PNG pixels.
    Png,
}

impl Picture {
    /// The type for a path's extension.
    pub(crate) fn of(path: &Path) -> Result<Picture, Error> {
        let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
        match ext.as_deref() {
            Some("svg") => Ok(Picture::Svg),
            Some("png") => Ok(Picture::Png),
            _ => Err(Error::Usage(format!(
                "{}: unknown picture type; use a .svg or .png file name",
                path.display()
            ))),
        }
    }
}

/// Encodes `scene` as SVG or PNG by the extension of `path`.
pub(crate) fn encode(scene: &Scene, path: &Path) -> Result<Vec<u8>, Error> {
    match Picture::of(path)? {
        Picture::Svg => Ok(scene.to_svg().into_bytes()),
        Picture::Png => {
            scene.to_png().map_err(|e| Error::Usage(format!("{}: {e}", path.display())))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lift::{HeightSource, Mounting};

    #[test]
    fn the_side_view_stands_a_floor_level_and_keeps_the_cameras_view_without_one() {
        let waist = Point3::new(0.3, 0.2, 5.0);
        let p = Point3::new(-0.1, 0.9, 5.4);
        // Without a floor: depth and the camera's y, about the Waist.
        let camera = World::of(None);
        let v = side_view(&p, &camera.in_world(&waist.coords), &camera);
        assert!((v - Point2::new(0.4, 0.7)).norm() < 1e-12);
        for (pitch, roll) in [(0.0, 0.0), (12.0, 2.0), (-15.0, -4.0)] {
            let up = pipeline::scene::mounting_up(pitch, roll).into_inner();
            let floor = FloorInfo::new(
                Mounting { height_m: Some(1.6), pitch_deg: pitch, roll_deg: roll },
                1.6,
                HeightSource::Given,
            );
            let world = World::of(Some(&floor));
            let w = world.in_world(&waist.coords);
            // Every floor point, near or far, lies on one level line in the
            // view, the Waist's height above the floor down the picture.
            let height = up.dot(&waist.coords) + 1.6;
            for (dx, dz) in [(0.0, 0.0), (0.5, 2.0), (-1.0, -1.5)] {
                let along = Vector3::new(dx, 0.0, dz) - up * up.dot(&Vector3::new(dx, 0.0, dz));
                let on_floor = Point3::from(waist.coords - up * height + along);
                assert!((up.dot(&on_floor.coords) + 1.6).abs() < 1e-12);
                assert!((side_view(&on_floor, &w, &world).y - height).abs() < 1e-12);
            }
            // A point straight above the Waist is straight above it in the view.
            let above = Point3::from(waist.coords + up * 0.5);
            assert!((side_view(&above, &w, &world) - Point2::new(0.0, -0.5)).norm() < 1e-12);
        }
    }
}
