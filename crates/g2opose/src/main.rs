//! `g2opose`: 2D human keypoints and a camera in, 3D poses out.
//!
//! The command owns the terminal: results go to stdout or files, notes and
//! errors to stderr, one line each. Every error names the file and the
//! problem and exits with code 1 (2 for a wrong command line); nothing panics.

mod demo;
mod error;
mod lift;
mod output;
mod people;
mod render;
mod stream;
mod views;

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use formats::camera_file;
use formats::keypoints::{self as input, Format};

use crate::error::Error;

const AFTER_HELP: &str = "\
Examples:
  g2opose demo
  g2opose lift --input openpose_json/ --image-size 1920x1080 --output poses.json
  g2opose lift --input results.json --format coco --camera camera.ron --output poses.bvh
  g2opose render --input poses.json --frame 120 --output frame120.png

The evaluation on Human3.6M is `cargo xtask eval` in the source tree (docs/results.md).
Formats and files: docs/cli.md.";

/// Lift 2D human keypoints (OpenPose, COCO/MMPose/YOLO-pose, MediaPipe, Human3.6M)
/// to 3D joints by graph optimization (G2O-Pose), on the CPU, without training.
#[derive(Debug, Parser)]
#[command(name = "g2opose", version, after_help = AFTER_HELP)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Lift a 2D keypoint sequence to 3D.
    #[command(after_help = "Examples:
  g2opose lift --input openpose_json/ --image-size 1920x1080 --output poses.json
  g2opose lift --input results.json --camera camera.ron --height 1.75 --output poses.bvh
  g2opose lift --input results.json --camera camera.ron --camera-height 2.1 --camera-pitch 15 -o poses.json
  cat frames.json | g2opose lift --input - --image-size 1280x720 --to csv > poses.csv")]
    Lift(LiftArgs),
    /// Draw a lifted frame: the 2D input, the 3D from the camera and from the side.
    #[command(after_help = "Examples:
  g2opose render --input poses.json --output first.svg
  g2opose render --input poses.json --every 50 --output frames/pose.png   (frames/pose-000050.png, ...)")]
    Render(RenderArgs),
    /// Lift the embedded demo sequence, print its accuracy and speed, and draw it.
    Demo(DemoArgs),
}

#[derive(Debug, Args)]
struct LiftArgs {
    /// The 2D keypoints: a JSON or CSV file, an OpenPose directory, or `-` for
    /// stdin (one JSON document, or JSON Lines). Given several times: the
    /// synchronized views of one scene, each with its `--camera` (or `--view`
    /// of one calibration file), lifted together.
    #[arg(long, short, required = true)]
    input: Vec<PathBuf>,
    /// The input format: openpose, coco, mediapipe, h36m or g2opose; guessed
    /// from the content when absent.
    #[arg(long, short, value_parser = parse_format)]
    format: Option<Format>,
    /// The keypoint layout, overriding the format's own: g2opose15, coco17, body25,
    /// body25b (OpenPose BODY_25B, Pose2Sim's), coco18, mediapipe33, halpe26,
    /// h36m17, sh16.
    #[arg(long, value_parser = input::parse_layout)]
    layout: Option<skeleton::Layout>,
    /// Make a corrupt frame file in an OpenPose directory an error; by default it
    /// becomes a gap with a warning naming it.
    #[arg(long)]
    strict: bool,
    /// The input's frames are unrelated still images (COCO results): lift each
    /// detection on its own, from default proportions. Sparse image ids imply it.
    #[arg(long)]
    images: bool,
    /// The camera (RON, or JSON by extension): fx, fy, cx, cy, width, height,
    /// distortion; or an OpenCV/Pose2Sim calibration `.toml` (with `--view` when
    /// it holds several cameras).
    #[arg(long, short)]
    camera: Vec<PathBuf>,
    /// The camera of a calibration `.toml` to lift through: its section name
    /// (`cam_01`) or its `name`; once per `--input` for several views.
    #[arg(long, requires = "camera")]
    view: Vec<String>,
    /// The image size, WIDTHxHEIGHT: for a default camera (60 degree field of view)
    /// and for normalized MediaPipe landmarks.
    #[arg(long, value_parser = camera_file::parse_image_size)]
    image_size: Option<(u32, u32)>,
    /// Output file: .json, .jsonl, .csv or .bvh. Standard output (JSON unless --to) when absent.
    #[arg(long, short)]
    output: Option<PathBuf>,
    /// The format written to standard output.
    #[arg(long, value_enum, conflicts_with = "output")]
    to: Option<StdoutKind>,
    /// Algorithm parameters (RON, pipeline::Params; see docs/pipeline.md).
    #[arg(long, short)]
    params: Option<PathBuf>,
    /// `paper`: the paper's Algorithm 1 without this project's rules beyond it
    /// (the Head and ankle rules, the limb bounds); `default`: everything.
    #[arg(long, value_enum, conflicts_with = "params")]
    mode: Option<Mode>,
    /// Who to lift when frames show several people: `all` (every track of at
    /// least 20 frames), `largest` (the largest in the image), or a track id
    /// (the file's `track_id`, else 0, 1, ... in order of appearance).
    #[arg(long, value_parser = people::parse_who, default_value = "all")]
    person: people::Who,
    /// The person's height in metres: sets the metric scale. Without it the Waist is
    /// placed about `supposed_depth_m` (5 m) from the camera.
    #[arg(long)]
    height: Option<f64>,
    /// The camera centre's height above the floor, metres: sets the metric
    /// scale from the floor under the person's ankles. Needs --camera-pitch.
    #[arg(long, requires = "camera_pitch", conflicts_with = "height")]
    camera_height: Option<f64>,
    /// Degrees the camera looks down from level (negative: up). Places the
    /// floor under the person: the output reports it, with the camera height
    /// it implies; the BVH and the side view stand on it.
    #[arg(long, allow_negative_numbers = true)]
    camera_pitch: Option<f64>,
    /// Degrees the camera is rolled: from the image's up to the floor's up,
    /// positive towards the image's right, with --camera-pitch.
    #[arg(long, requires = "camera_pitch", allow_negative_numbers = true, default_value_t = 0.0)]
    camera_roll: f64,
    /// With `--input - --to jsonl`: the frames with a person held for Step 1
    /// before the first lifted frame is written.
    #[arg(long, default_value_t = pipeline::scene::WARMUP_FRAMES)]
    warmup: usize,
    /// With `--input - --to jsonl`: write each frame this many seconds late,
    /// smoothed over the frames around it that have arrived (the whole-clip
    /// smoothing's Gaussian, cut at the lag). 0 writes each frame on arrival.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    lag: f64,
    /// Frames per second of the input, overriding what the file says (the
    /// whole-clip smoothing works in seconds; without either, 30 is assumed).
    #[arg(long)]
    fps: Option<f64>,
    /// Print nothing but errors.
    #[arg(long, short)]
    quiet: bool,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Mode {
    Paper,
    Default,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum StdoutKind {
    Json,
    Csv,
    Bvh,
    /// JSON Lines: a header line, then one line per frame. With `--input -`,
    /// each frame is written (and flushed) as soon as it is lifted.
    Jsonl,
}

#[derive(Debug, Args)]
struct RenderArgs {
    /// A lifted file written by `g2opose lift --output X.json`.
    #[arg(long, short)]
    input: PathBuf,
    /// The frame to draw (default: the first with a pose).
    #[arg(long, conflicts_with = "every")]
    frame: Option<usize>,
    /// Draw every K-th frame, one file each, numbered after the output's stem.
    #[arg(long)]
    every: Option<usize>,
    /// The picture: .svg or .png.
    #[arg(long, short)]
    output: PathBuf,
}

#[derive(Debug, Args)]
struct DemoArgs {
    /// Where to write the picture (.svg or .png).
    #[arg(long, short, default_value = "g2opose-demo.svg")]
    output: PathBuf,
}

fn parse_format(text: &str) -> Result<Format, String> {
    Format::from_name(text).ok_or_else(|| {
        let names: Vec<&str> = Format::ALL.iter().map(|f| f.name()).collect();
        format!("unknown format {text:?}; expected one of {}", names.join(", "))
    })
}

fn main() -> ExitCode {
    // The last line of defence: a bug must still end in one line, not a backtrace.
    std::panic::set_hook(Box::new(|info| {
        let at =
            info.location().map(|l| format!(" at {}:{}", l.file(), l.line())).unwrap_or_default();
        eprintln!("g2opose: internal error{at}; please report it");
    }));
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            // clap's message, on one line like every other error.
            let text = e.render().to_string();
            let line = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("invalid arguments");
            eprintln!("g2opose: error: {} (see --help)", line.trim_start_matches("error: "));
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Lift(a) => run_lift(&a),
        Command::Render(a) => run_render(&a),
        Command::Demo(a) => demo::run(&a.output),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("g2opose: error: {e}");
            let usage = matches!(e, Error::Usage(_) | Error::Formats(formats::Error::ImageSize(_)));
            ExitCode::from(if usage { 2 } else { 1 })
        }
    }
}

/// A note (or, for text starting with `warning:`, a warning) on stderr.
fn note(quiet: bool, text: &str) {
    if !quiet {
        if text.starts_with("warning:") {
            eprintln!("g2opose: {text}");
        } else {
            eprintln!("g2opose: note: {text}");
        }
    }
}

fn read_params(path: Option<&Path>) -> Result<pipeline::Params, Error> {
    match path {
        None => Ok(pipeline::Params::default()),
        Some(p) => {
            let text = input::read_capped(p, 1 << 20)?;
            pipeline::Params::from_ron(&text).map_err(|e| Error::input(p, e.to_string()))
        }
    }
}

/// `--camera-pitch`, `--camera-roll` and `--camera-height`, checked; `None`
/// without `--camera-pitch`.
fn mounting(a: &LiftArgs) -> Result<Option<lift::Mounting>, Error> {
    let Some(pitch_deg) = a.camera_pitch else { return Ok(None) };
    if let Some(h) = a.camera_height
        && !(h.is_finite() && (0.05..=100.0).contains(&h))
    {
        return Err(Error::Usage(format!(
            "--camera-height {h}: expected metres between 0.05 and 100"
        )));
    }
    if !(pitch_deg.is_finite() && pitch_deg.abs() < 90.0) {
        return Err(Error::Usage(format!(
            "--camera-pitch {pitch_deg}: expected degrees below level, between -90 and 90"
        )));
    }
    if !(a.camera_roll.is_finite() && a.camera_roll.abs() <= 90.0) {
        return Err(Error::Usage(format!(
            "--camera-roll {}: expected degrees between -90 and 90",
            a.camera_roll
        )));
    }
    if a.input.len() > 1 {
        return Err(Error::Usage(
            "--camera-pitch applies to one view; with several, each camera's extrinsics place the views in the world".into(),
        ));
    }
    Ok(Some(lift::Mounting { height_m: a.camera_height, pitch_deg, roll_deg: a.camera_roll }))
}

fn run_lift(a: &LiftArgs) -> Result<(), Error> {
    let params = match a.mode {
        Some(Mode::Paper) => pipeline::Params::paper(),
        Some(Mode::Default) => pipeline::Params::default(),
        None => read_params(a.params.as_deref())?,
    };
    if let Some(h) = a.height
        && !(h.is_finite() && (0.3..=3.0).contains(&h))
    {
        return Err(Error::Usage(format!("--height {h}: expected metres between 0.3 and 3")));
    }
    let mounting = mounting(a)?;
    // Check the output before the work, so a typo does not cost a long run.
    let kind = match (&a.output, a.to) {
        (Some(p), _) => output::Kind::of(p)?,
        (None, Some(StdoutKind::Csv)) => output::Kind::Csv,
        (None, Some(StdoutKind::Bvh)) => output::Kind::Bvh,
        (None, Some(StdoutKind::Jsonl)) => output::Kind::Jsonl,
        (None, _) => output::Kind::Json,
    };
    let read = input::ReadOptions {
        format: a.format,
        image_size: a.image_size,
        layout: a.layout,
        strict: a.strict,
        images: a.images,
    };
    if let Some(f) = a.fps
        && !(f.is_finite() && f > 0.0 && f <= 10_000.0)
    {
        return Err(Error::Usage(format!("--fps {f}: expected frames per second, above 0")));
    }
    if a.input.len() > 1 {
        return views::run(a, params, kind, &read);
    }
    if a.camera.len() > 1 || a.view.len() > 1 {
        return Err(Error::Usage(
            "several --camera or --view need as many --input (one per view)".into(),
        ));
    }
    let path = &a.input[0];
    if path.as_os_str() == "-" && a.to == Some(StdoutKind::Jsonl) {
        return run_stream(a, params, &read);
    }
    if a.lag != 0.0 {
        return Err(Error::Usage(
            "--lag is for streams (--input - --to jsonl); a file is smoothed as a whole clip"
                .into(),
        ));
    }
    let mut input = if path.as_os_str() == "-" {
        input::read_stdin(&read)?
    } else {
        if let Some(out) = &a.output {
            output::refuse_overwriting_input(out, path)?;
        }
        input::read(path, &read)?
    };
    for n in &input.notes {
        note(a.quiet, n);
    }
    if a.fps.is_some() {
        input.fps = a.fps;
    }
    let camera = match (a.camera.first(), &input.camera, a.image_size.or(input.image_size)) {
        (Some(c), _, _) => camera_file::read_view(c, a.view.first().map(String::as_str))?,
        (None, Some(c), _) => *c,
        (None, None, Some((w, h))) => {
            let c = camera_file::default_for(w, h)?;
            note(
                a.quiet,
                &format!(
                    "warning: no --camera: assuming a pinhole with a {}° horizontal field of view for {w}x{h} (fx = fy = {:.1} px); give --camera for calibrated results",
                    camera::DEFAULT_HORIZONTAL_FOV_DEG,
                    c.intrinsics().fx()
                ),
            );
            c
        }
        (None, None, None) => {
            return Err(Error::Usage(format!(
                "{}: no camera: give --camera CAMERA.ron or --image-size WIDTHxHEIGHT",
                path.display()
            )));
        }
    };
    let options = lift::Options {
        params,
        height_m: a.height,
        mounting,
        progress: !a.quiet,
        proportions: None,
        reach_gains: None,
    };
    let (tracks, who) = people::choose(&input, a.person)?;
    if let Some(n) = who {
        note(a.quiet, &n);
    }
    let several = tracks.len() > 1;
    let mut lifted = Vec::with_capacity(tracks.len());
    for t in tracks {
        let mut notes = Vec::new();
        lifted.push((t.id, lift::lift(&input, &t.frames, &camera, &options, &mut notes)?));
        for n in &notes {
            let who = if several { format!("person {}: ", t.id) } else { String::new() };
            note(a.quiet, &format!("{who}{n}"));
        }
    }
    write_clip(&people::LiftedClip::of(lifted), kind, a.output.as_deref(), path, a.quiet)
}

/// Writes `clip` as `kind` to `output` (one file per person for BVH of
/// several), or to standard output, and says what was done.
fn write_clip(
    clip: &people::LiftedClip,
    kind: output::Kind,
    output: Option<&Path>,
    input: &Path,
    quiet: bool,
) -> Result<(), Error> {
    let several = clip.people.len() > 1;
    let texts = output::render(clip, kind)?;
    match output {
        Some(p) => {
            for (id, text) in &texts {
                let path = id.map_or_else(
                    || p.to_path_buf(),
                    |id| output::tagged_path(p, &format!("p{id}")),
                );
                output::write_atomic(&path, text.as_bytes())?;
            }
        }
        None if texts.len() > 1 => {
            return Err(Error::Usage(format!(
                "{}: {} people: BVH holds one; give --output NAME.bvh (one file per person, NAME.pID.bvh) or --person ID",
                input.display(),
                texts.len()
            )));
        }
        None => {
            let mut out = std::io::stdout().lock();
            // A closed pipe (`| head`) is not an error worth a message.
            for (_, text) in &texts {
                let _ = out.write_all(text.as_bytes()).and_then(|()| out.flush());
            }
        }
    }
    let gaps: usize = clip.people.iter().map(|p| p.frames.iter().filter(|f| f.gap).count()).sum();
    note(
        quiet,
        &format!(
            "lifted {} frames{} ({} gaps) at {:.0} frames/s{}",
            clip.frames(),
            if several { format!(" of {} people", clip.people.len()) } else { String::new() },
            gaps,
            clip.lifting_fps,
            match (output, texts.len()) {
                (Some(p), 1) => format!(" -> {}", p.display()),
                (Some(p), n) =>
                    format!(" -> {n} files {}", output::tagged_path(p, "pID").display()),
                (None, _) => String::new(),
            }
        ),
    );
    Ok(())
}

/// `--input - --to jsonl`: frames in as JSON Lines, out as soon as lifted.
fn run_stream(
    a: &LiftArgs,
    params: pipeline::Params,
    read: &input::ReadOptions,
) -> Result<(), Error> {
    if a.warmup == 0 {
        return Err(Error::Usage("--warmup must be at least 1 frame".into()));
    }
    if !(a.lag.is_finite() && (0.0..=10.0).contains(&a.lag)) {
        return Err(Error::Usage(format!("--lag {}: expected seconds, 0 to 10", a.lag)));
    }
    let camera = match (a.camera.first(), a.image_size) {
        (Some(path), _) => camera_file::read_view(path, a.view.first().map(String::as_str))?,
        (None, Some((w, h))) => {
            let c = camera_file::default_for(w, h)?;
            note(
                a.quiet,
                &format!(
                    "warning: no --camera: assuming a pinhole with a {}° horizontal field of view for {w}x{h}",
                    camera::DEFAULT_HORIZONTAL_FOV_DEG
                ),
            );
            c
        }
        (None, None) => {
            return Err(Error::Usage(
                "<stdin>: no camera: give --camera CAMERA.ron or --image-size WIDTHxHEIGHT".into(),
            ));
        }
    };
    let options = stream::StreamOptions {
        params,
        image_size: read.image_size,
        layout: read.layout,
        warmup: a.warmup,
        height_m: a.height,
        mounting: mounting(a)?,
        fps: a.fps,
        lag_s: a.lag,
    };
    let stdin = std::io::stdin().lock();
    let stdout = std::io::stdout().lock();
    let quiet = a.quiet;
    let n = stream::run(stdin, stdout, &camera, &options, &mut |t| note(quiet, &t))?;
    note(a.quiet, &format!("lifted {n} frames from the stream"));
    Ok(())
}

fn run_render(a: &RenderArgs) -> Result<(), Error> {
    render::Picture::of(&a.output)?; // before the work
    output::refuse_overwriting_input(&a.output, &a.input)?;
    let (clip, camera) = people::LiftedClip::read(&a.input)?;
    let count = clip.frames();
    let indices: Vec<usize> = match (a.frame, a.every) {
        (_, Some(0)) => return Err(Error::Usage("--every must be at least 1".into())),
        (_, Some(k)) => (0..count).step_by(k).collect(),
        (Some(n), None) if n < count => vec![n],
        (Some(n), None) => {
            return Err(Error::Usage(format!(
                "{}: --frame {n}: the file has {count} frames",
                a.input.display()
            )));
        }
        (None, None) => vec![
            (0..count)
                .find(|&i| clip.people.iter().any(|p| p.frames[i].joints_m.is_some()))
                .ok_or_else(|| Error::input(&a.input, "no frame has a pose"))?,
        ],
    };
    for &i in &indices {
        let first = &clip.people[0].frames[i];
        let title = format!(
            "frame {}{}",
            first.index,
            first.name.as_ref().map(|n| format!(" ({n})")).unwrap_or_default()
        );
        // Everyone seen in the frame.
        let everyone: Vec<(skeleton::Pose2, Option<skeleton::Pose3>)> = clip
            .people
            .iter()
            .map(|p| (p.frames[i].pose2(), p.frames[i].pose()))
            .filter(|(k, p)| k.detected() > 0 || p.is_some())
            .collect();
        let floor = clip.people.iter().find_map(|p| p.floor.as_ref());
        let scene = render::frame_scene(&camera, &everyone, floor, &title);
        let path =
            if a.every.is_some() { numbered(&a.output, first.index) } else { a.output.clone() };
        output::write_atomic(&path, &render::encode(&scene, &path)?)?;
    }
    eprintln!("g2opose: note: drew {} frame(s)", indices.len());
    Ok(())
}

/// `dir/name.png` with index 50 is `dir/name-000050.png`.
fn numbered(path: &Path, index: usize) -> PathBuf {
    let stem = path.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let ext = path.extension().map_or_else(String::new, |e| e.to_string_lossy().into_owned());
    path.with_file_name(format!("{stem}-{index:06}.{ext}"))
}
