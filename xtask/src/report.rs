//! The evaluation report: the Markdown printed and written, the JSON that
//! other tools read, and the SVG plots, with the paper's numbers beside ours.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::{Map, Value, json};
use skeleton::{Joint, Layout};

use crate::eval::{Input, Scores, Summary};
use crate::{paper, plot};

fn f1(x: f64) -> String {
    format!("{x:.1}")
}

fn paper_or_dash(x: Option<f64>) -> String {
    x.map_or_else(|| "–".to_string(), f1)
}

fn mean(v: &[(String, f64)]) -> f64 {
    v.iter().map(|(_, e)| e).sum::<f64>() / v.len().max(1) as f64
}

const CORRECTIONS: [&str; 5] = ["left_leg", "right_leg", "neck", "left_arm", "right_arm"];

/// The report as Markdown. With `plots`, the file names of the SVGs to link.
pub(crate) fn markdown(s: &Summary<'_>, plots: Option<&Plots>) -> String {
    let m = s.main;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# cargo xtask eval: input {:?}, subjects {}{}\n",
        s.input,
        s.subjects.join(" "),
        if s.quick { " (--quick: the first 200 frames of each sequence)" } else { "" }
    );
    let _ = writeln!(
        out,
        "Eq. 37 MPJPE over the frames whose true root depth stays within T = {} m of the first frame (kept), and over all frames. The paper's numbers are for S9/S11 (Table 6, given 2D).\n",
        s.params.depth_threshold_m
    );
    out.push_str("| action | MPJPE kept (mm) | paper | kept / all frames | MPJPE all | PA-MPJPE | orientation acc. (Eq. 34) |\n|---|---|---|---|---|---|---|\n");
    for (action, a) in &m.per_action {
        let (oc, on) = m.orientation.get(action).copied().unwrap_or((0, 0));
        let _ = writeln!(
            out,
            "| {action} | {:.1} | {} | {} / {} | {:.1} | {:.1} | {:.3} |",
            a.kept_mm(),
            paper_or_dash(paper::mpjpe(action)),
            a.kept,
            a.all,
            a.all_mm(),
            a.pa_mm(),
            oc as f64 / on.max(1) as f64
        );
    }
    let all: usize = m.per_action.values().map(|a| a.all).sum();
    let all_sum: f64 = m.per_action.values().map(|a| a.all_sum).sum();
    let pa_sum: f64 = m.per_action.values().map(|a| a.pa_sum).sum();
    let _ = writeln!(
        out,
        "| **average** (frame-weighted) | **{:.1}** | {} | {} / {all} | {:.1} | {:.1} | {:.3} |\n",
        m.kept_average(),
        f1(paper::MPJPE_AVERAGE_MM),
        m.kept_frames(),
        all_sum / all.max(1) as f64,
        pa_sum / all.max(1) as f64,
        m.orientation_average()
    );
    if let Some(p) = plots {
        let _ = writeln!(out, "![MPJPE per action]({})\n", p.mpjpe);
    }
    let detected = s.input == Input::Sh;
    let _ = writeln!(out, "| metric | ours | paper |\n|---|---|---|");
    let (props, lengths) = if detected {
        (&paper::PROPORTION_DETECTED_PER_SUBJECT, &paper::LENGTH_DETECTED_PER_SUBJECT)
    } else {
        (&paper::PROPORTION_GT_PER_SUBJECT, &paper::LENGTH_GT_PER_SUBJECT)
    };
    let with_paper = |v: &[(String, f64)], table: &[(&str, f64)], digits: usize| {
        v.iter()
            .map(|(s, e)| match paper::per_subject(table, s) {
                Some(p) => format!("{s} {e:.digits$} ({p:.digits$})"),
                None => format!("{s} {e:.digits$}"),
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(
        out,
        "| bone proportion error, Eq. 30 (Tables 2-3; the paper's per subject in brackets) | {} (average {:.3}) | {:.3} ({}) |",
        with_paper(&m.proportion_errors, props, 3),
        mean(&m.proportion_errors),
        if detected { paper::PROPORTION_ERROR_DETECTED } else { paper::PROPORTION_ERROR_GT },
        if detected { "CPN detections" } else { "GT 2D" }
    );
    let _ = writeln!(
        out,
        "| bone length error, Eq. 31, mm (Table 4; first 10 frames of each view of Directions, Discussion) | {} (average {:.1}) | {:.1} |",
        with_paper(&m.length_errors, lengths, 1),
        mean(&m.length_errors),
        if detected { paper::LENGTH_ERROR_DETECTED_MM } else { paper::LENGTH_ERROR_GT_MM }
    );
    let _ = writeln!(
        out,
        "| orientation accuracy, Eqs. 32-35 (Figure 14) | {:.3} | {:.3} ({}) |",
        m.orientation_average(),
        if detected { paper::ORIENTATION_DETECTED } else { paper::ORIENTATION_GT },
        if detected { "CPN" } else { "GT 2D" }
    );
    let rates = m.correction_rates();
    for (k, name) in CORRECTIONS.iter().enumerate() {
        let _ = writeln!(
            out,
            "| correction success, Eq. 36 (Table 5): {name} | {:.3} ({} corrections) | {:.3} |",
            rates[k],
            m.corrections[k].1,
            paper::CORRECTION_SUCCESS[k].1
        );
    }
    let _ = writeln!(
        out,
        "| correction success, average | {:.3} | {:.3} |",
        rates.iter().sum::<f64>() / 5.0,
        paper::CORRECTION_SUCCESS[5].1
    );
    let _ = writeln!(
        out,
        "| frames per second, lifting only, one thread (Table 7) | {:.0} | {:.0} |",
        s.fps_single,
        paper::FPS
    );
    let _ = writeln!(
        out,
        "| frames per second, all cores ({} threads) | {:.0} | – |",
        rayon::current_num_threads(),
        s.fps_all
    );
    let _ = writeln!(
        out,
        "| frames lifted / re-initializations / gaps / solved out of regime | {} / {} / {} / {} | – |\n",
        m.lifted_frames, m.reinitialized, m.gaps, m.out_of_regime
    );
    let share = |n: usize| 100.0 * n as f64 / m.lifted_frames.max(1) as f64;
    let _ = writeln!(
        out,
        "Two passes (`both_directions`, `blend_cost_ratio`): legs from the backward pass in {:.1} % of the frames, the upper body in {:.1} %, the mean of the two in {:.1} %.\n",
        share(m.backward_legs),
        share(m.backward_upper),
        share(m.blended)
    );
    let q = m.reprojection_quantiles(&[0.5, 0.9, 0.99, 1.0]);
    let _ = writeln!(
        out,
        "Guards (docs/reliability.md): {} jumps, {} retried solves, swaps undone in {} (arms) and {} (legs) frames, {} failed solves; RMS reprojection error median {:.1} px, 90 % {:.1}, 99 % {:.1}, max {:.1}.\n",
        m.jumps, m.retried, m.swapped_arms, m.swapped_legs, m.failed, q[0], q[1], q[2], q[3]
    );
    let joints: Vec<String> = Joint::ALL[1..]
        .iter()
        .map(|j| {
            format!("{} {:.0}", j.name(), m.per_joint[j.index()] / m.per_joint_n.max(1) as f64)
        })
        .collect();
    let _ = writeln!(out, "Per joint (mm, kept frames): {}.\n", joints.join(", "));
    let [legs, upper] = m.iterations_per_frame();
    let [legs_rejected, upper_rejected] = m.rejected_per_frame();
    let _ = writeln!(
        out,
        "LM iterations per solved frame: legs {legs:.2}, upper body {upper:.2}; steps rejected: legs {legs_rejected:.2}, upper body {upper_rejected:.2}. Whole-clip smoothing and refit: {:.0} frames per second (one thread; off when 0).\n",
        if m.smooth_seconds > 0.0 { m.lifted_frames as f64 / m.smooth_seconds } else { 0.0 }
    );
    let subjects: Vec<String> =
        m.per_subject_kept().iter().map(|(k, v)| format!("{k} {v:.1}")).collect();
    let _ = writeln!(
        out,
        "Per subject (Eq. 37 MPJPE, mm, kept frames): {}; each frame scaled by its own lifted Waist depth instead of the supposed depth: {:.1}; head flips {}; frames with a bone more than 1 % off its length {} (largest {:.1} %).\n",
        subjects.join(", "),
        m.own_depth_average(),
        m.head_flips,
        m.bone_off.0,
        100.0 * m.bone_off.1
    );
    if let Some([normal, pitch, torso, torso_pitch]) = m.floor_scale_percentiles() {
        let line = |[p10, p50, p90, abs]: [f64; 4]| {
            format!("{p10:+.1} / {p50:+.1} / {p90:+.1} (median |.| {abs:.1})")
        };
        let _ = writeln!(
            out,
            "Metric scale from the true camera height (`pipeline::scene::floor_under`), error % at the 10th / 50th / 90th percentile of the {} views: with the true floor normal {}; with the true pitch and no roll {}; with the torso's up (`torso_up`) {}; the torso's pitch error, degrees {}.\n",
            m.floor_scale.len(),
            line(normal),
            line(pitch),
            line(torso),
            line(torso_pitch)
        );
    }
    let errors = m.depth_errors();
    let depth: Vec<String> = Joint::ALL[1..]
        .iter()
        .map(|j| {
            let (signed, absolute) = errors[j.index()];
            format!("{} {signed:+.0}/{absolute:.0}", j.name())
        })
        .collect();
    let _ = writeln!(
        out,
        "Depth error per joint, mean signed / mean absolute (mm, kept frames, positive: too far): {}.\n",
        depth.join(", ")
    );
    let rates = m.wrong_side_rates();
    let sides: Vec<String> = Joint::ALL[1..]
        .iter()
        .map(|j| format!("{} {:.0} %", bone_name(*j), 100.0 * rates[j.index()]))
        .collect();
    let _ = writeln!(
        out,
        "Wrong depth side per bone (all frames with a pose, where the child lies more than 5 cm from its parent along its ray): {}.\n",
        sides.join(", ")
    );
    if let Some(steps) = s.ablation {
        out.push_str("## Ablation (Figure 16): loss terms, then corrections, added one by one\n\n");
        table_per_action(
            &mut out,
            "step",
            &steps.iter().map(|(n, sc)| (n.to_string(), sc)).collect::<Vec<_>>(),
        );
        if let Some(p) = plots.and_then(|p| p.ablation.as_ref()) {
            let _ = writeln!(out, "![ablation]({p})\n");
        }
    }
    if let Some(ranges) = &s.depth_range {
        out.push_str("## Depth-range sensitivity (Figure 17): frames whose true root depth stays within T of the first\n\n");
        out.push_str("| T (m) | MPJPE (mm) | frames | paper |\n|---|---|---|---|\n");
        for (t, (avg, _, n)) in ranges {
            let paper =
                paper::DEPTH_RANGE_MM.iter().find(|(pt, _)| (pt - t).abs() < 1e-9).map(|(_, v)| *v);
            let _ = writeln!(out, "| {t} | {avg:.1} | {n} | {} |", paper_or_dash(paper));
        }
        out.push('\n');
        if let Some(p) = plots.and_then(|p| p.depth_range.as_ref()) {
            let _ = writeln!(out, "![depth range]({p})\n");
        }
    }
    if let Some(depths) = s.initial_depth {
        out.push_str("## Initial-depth sensitivity (Figure 18): supposed Waist depth d_s\n\n");
        table_per_action(
            &mut out,
            "d_s (m)",
            &depths.iter().map(|(d, sc)| (format!("{d}"), sc)).collect::<Vec<_>>(),
        );
        if let Some(p) = plots.and_then(|p| p.initial_depth.as_ref()) {
            let _ = writeln!(out, "![initial depth]({p})\n");
        }
    }
    if s.params.proportion_prior.is_some() {
        let _ = writeln!(
            out,
            "Proportion prior (`--prior others`): each subject's Step 1 may only exceed the mean of the other subjects' true proportions; the parameters below show the mean of those priors.\n"
        );
    }
    let _ = writeln!(
        out,
        "Joint mapping: {}. Parameters: `{}`.",
        mapping(s)
            .iter()
            .map(|(j, d)| format!("{j} = {}", d.as_str().unwrap_or("")))
            .collect::<Vec<_>>()
            .join("; "),
        s.params.to_ron().unwrap_or_default().split_whitespace().collect::<Vec<_>>().join(" ")
    );
    out
}

fn table_per_action(out: &mut String, what: &str, rows: &[(String, &Scores)]) {
    let actions: Vec<String> =
        rows.first().map(|(_, s)| s.per_action.keys().cloned().collect()).unwrap_or_default();
    let _ = writeln!(out, "| {what} | {} | average |", actions.join(" | "));
    let _ = writeln!(out, "|---|{}---|", "---|".repeat(actions.len()));
    for (name, sc) in rows {
        let per: Vec<String> = sc.per_action_kept().iter().map(|(_, v)| f1(*v)).collect();
        let _ = writeln!(out, "| {name} | {} | {:.1} |", per.join(" | "), sc.kept_average());
    }
    out.push('\n');
}

fn mapping(s: &Summary<'_>) -> Vec<(String, Value)> {
    let layout = if s.input == Input::Sh { Layout::StackedHourglass16 } else { Layout::H36m17 };
    [Joint::Neck, Joint::Head, Joint::Waist]
        .iter()
        .map(|j| (j.name().to_string(), json!(layout.describe(*j, s.head))))
        .collect()
}

fn per_action(v: &[(String, f64)]) -> Value {
    Value::Object(
        v.iter().filter(|(_, x)| x.is_finite()).map(|(a, x)| (a.clone(), json!(x))).collect(),
    )
}

fn by_subject(v: &[(String, f64)]) -> Value {
    Value::Object(v.iter().map(|(s, e)| (s.clone(), json!(e))).collect())
}

/// The JSON report (issue 6's keys, and more).
pub(crate) fn json(s: &Summary<'_>) -> Value {
    let m = s.main;
    let weighted = |f: &dyn Fn(&crate::eval::ActionSums) -> (f64, usize)| {
        let (a, n) = m.per_action.values().map(f).fold((0.0, 0), |(a, n), (b, k)| (a + b, n + k));
        a / n.max(1) as f64
    };
    let per = |f: &dyn Fn(&crate::eval::ActionSums) -> f64| -> Value {
        Value::Object(m.per_action.iter().map(|(a, v)| (a.clone(), json!(f(v)))).collect())
    };
    let rates = m.correction_rates();
    let mut correction: Map<String, Value> =
        CORRECTIONS.iter().zip(rates).map(|(n, r)| (n.to_string(), json!(r))).collect();
    correction.insert("average".into(), json!(rates.iter().sum::<f64>() / 5.0));
    correction.insert(
        "corrections".into(),
        Value::Object(
            CORRECTIONS
                .iter()
                .zip(&m.corrections)
                .map(|(n, (_, c))| (n.to_string(), json!(c)))
                .collect(),
        ),
    );
    let q = m.reprojection_quantiles(&[0.5, 0.9, 0.99, 1.0]);
    let mut report = json!({
        "input": format!("{:?}", s.input),
        "subjects": s.subjects,
        "quick": s.quick,
        "frames_total": m.lifted_frames,
        "frames_evaluated": m.kept_frames(),
        "mpjpe_mm": { "per_action": per(&crate::eval::ActionSums::kept_mm), "average": m.kept_average() },
        "mpjpe_all_frames_mm": { "per_action": per(&crate::eval::ActionSums::all_mm), "average": weighted(&|v| (v.all_sum, v.all)) },
        "pa_mpjpe_mm": { "per_action": per(&crate::eval::ActionSums::pa_mm), "average": weighted(&|v| (v.pa_sum, v.all)) },
        "mpjpe_per_subject_mm": by_subject(&m.per_subject_kept()),
        "mpjpe_own_depth_mm": m.own_depth_average(),
        "lm_iterations_per_frame": { "legs": m.iterations_per_frame()[0], "upper": m.iterations_per_frame()[1] },
        "lm_rejected_per_frame": { "legs": m.rejected_per_frame()[0], "upper": m.rejected_per_frame()[1] },
        "depth_error_mm": Value::Object(Joint::ALL[1..].iter().map(|j| {
            let (signed, absolute) = m.depth_errors()[j.index()];
            (j.name().to_string(), json!({ "signed": signed, "absolute": absolute }))
        }).collect()),
        "wrong_side": Value::Object(Joint::ALL[1..].iter().map(|j| (bone_name(*j), json!(m.wrong_side_rates()[j.index()]))).collect()),
        "per_joint_mm": Value::Object(Joint::ALL[1..].iter().map(|j| (j.name().to_string(), json!(m.per_joint[j.index()] / m.per_joint_n.max(1) as f64))).collect()),
        "proportion_error": { "per_subject": by_subject(&m.proportion_errors), "average": mean(&m.proportion_errors) },
        "bone_length_error_mm": { "per_subject": by_subject(&m.length_errors), "average": mean(&m.length_errors) },
        "orientation_accuracy": {
            "per_action": Value::Object(m.orientation.iter().map(|(a, (c, n))| (a.clone(), json!(*c as f64 / (*n).max(1) as f64))).collect()),
            "average": m.orientation_average(),
        },
        "correction_success": correction,
        "fps_single_thread": s.fps_single,
        "fps_all_threads": s.fps_all,
        "threads": rayon::current_num_threads(),
        "reinitializations": m.reinitialized,
        "gaps": m.gaps,
        "frames_out_of_regime": m.out_of_regime,
        "passes": {
            "note": "frames of the whole clip's two passes (both_directions, blend_cost_ratio): legs and upper body from the backward pass, and the mean of the two",
            "backward_legs": m.backward_legs, "backward_upper": m.backward_upper, "blended": m.blended,
        },
        "guards": {
            "jumps": m.jumps, "retried": m.retried, "swapped_arms": m.swapped_arms,
            "swapped_legs": m.swapped_legs, "failed": m.failed,
            "reprojection_px": { "median": q[0], "p90": q[1], "p99": q[2], "max": q[3] },
        },
        "floor_scale_error": m.floor_scale_percentiles().map(|[normal, pitch, torso, torso_pitch]| {
            let q = |[p10, p50, p90, abs]: [f64; 4]| json!({"p10": p10, "p50": p50, "p90": p90, "median_abs": abs});
            json!({
                "note": "percent; the metric scale from the true camera height over the true scale, less 1, per view; torso_pitch_error in degrees",
                "views": m.floor_scale.len(),
                "true_normal": q(normal),
                "true_pitch_no_roll": q(pitch),
                "torso_up": q(torso),
                "torso_pitch_error_deg": q(torso_pitch),
            })
        }),
        "joint_mapping": Value::Object(mapping(s).into_iter().collect()),
        "params": s.params.to_ron().unwrap_or_default(),
        "paper": {
            "note": "Sun et al., Sensors 2022, test subjects S9 and S11",
            "mpjpe_mm": { "per_action": Value::Object(paper::MPJPE_MM.iter().map(|(a, v)| (a.to_string(), json!(v))).collect()), "average": paper::MPJPE_AVERAGE_MM },
            "correction_success": Value::Object(paper::CORRECTION_SUCCESS.iter().map(|(a, v)| (a.to_string(), json!(v))).collect()),
            "orientation_accuracy": { "gt": paper::ORIENTATION_GT, "detected": paper::ORIENTATION_DETECTED },
            "proportion_error": { "gt": paper::PROPORTION_ERROR_GT, "detected": paper::PROPORTION_ERROR_DETECTED },
            "bone_length_error_mm": { "gt": paper::LENGTH_ERROR_GT_MM, "detected": paper::LENGTH_ERROR_DETECTED_MM },
            "fps": paper::FPS,
        },
    });
    if let Some(steps) = s.ablation {
        report["ablation"] = Value::Array(
            steps
                .iter()
                .map(|(n, sc)| json!({"step": n, "per_action": per_action(&sc.per_action_kept()), "average": sc.kept_average()}))
                .collect(),
        );
    }
    if let Some(ranges) = &s.depth_range {
        report["depth_range"] = Value::Array(
            ranges
                .iter()
                .map(|(t, (avg, per, n))| json!({"t_m": t, "average": avg, "per_action": per_action(per), "frames": n}))
                .collect(),
        );
    }
    if let Some(depths) = s.initial_depth {
        report["initial_depth"] = Value::Array(
            depths
                .iter()
                .map(|(d, sc)| json!({"d_s_m": d, "per_action": per_action(&sc.per_action_kept()), "average": sc.kept_average()}))
                .collect(),
        );
    }
    report
}

/// File names of the plots, relative to the report.
pub(crate) struct Plots {
    mpjpe: String,
    ablation: Option<String>,
    depth_range: Option<String>,
    initial_depth: Option<String>,
}

fn sibling(path: &Path, suffix: &str) -> PathBuf {
    let stem =
        path.file_stem().map_or_else(|| "report".into(), |s| s.to_string_lossy().into_owned());
    path.with_file_name(format!("{stem}{suffix}"))
}

fn write_atomic(path: &Path, text: &str) -> Result<(), String> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).map_err(|e| format!("{}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("{}: {e}", path.display()))
}

/// The curves of a per-action table: one line per action and the average.
fn curves(rows: &[(String, &Scores)]) -> Vec<(String, Vec<f64>)> {
    let actions: Vec<String> =
        rows.first().map(|(_, s)| s.per_action.keys().cloned().collect()).unwrap_or_default();
    let mut out: Vec<(String, Vec<f64>)> = actions
        .iter()
        .map(|a| {
            (
                a.clone(),
                rows.iter()
                    .map(|(_, s)| s.per_action.get(a).map_or(f64::NAN, |v| v.kept_mm()))
                    .collect(),
            )
        })
        .collect();
    out.push(("average".into(), rows.iter().map(|(_, s)| s.kept_average()).collect()));
    out
}

/// Writes `path` (JSON), its `.md` and its `.svg` plots.
pub(crate) fn write(s: &Summary<'_>, path: &Path) -> Result<(), String> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let name =
        |p: &Path| p.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let m = s.main;
    let actions: Vec<String> = m.per_action.keys().cloned().collect();
    let ours: Vec<Option<f64>> = m.per_action_kept().iter().map(|(_, v)| Some(*v)).collect();
    let theirs: Vec<Option<f64>> = actions.iter().map(|a| paper::mpjpe(a)).collect();
    let mpjpe_path = sibling(path, "-mpjpe.svg");
    write_atomic(
        &mpjpe_path,
        &plot::bars(
            "Eq. 37 MPJPE per action (kept frames)",
            "mm",
            &actions,
            &[("ours".to_string(), ours), ("paper (S9/S11)".to_string(), theirs)],
        ),
    )?;
    let mut plots =
        Plots { mpjpe: name(&mpjpe_path), ablation: None, depth_range: None, initial_depth: None };
    if let Some(steps) = s.ablation {
        let p = sibling(path, "-ablation.svg");
        let rows: Vec<(String, &Scores)> =
            steps.iter().map(|(n, sc)| (n.to_string(), sc)).collect();
        let xs: Vec<String> = rows.iter().map(|(n, _)| n.clone()).collect();
        write_atomic(
            &p,
            &plot::lines(
                "Ablation (Figure 16)",
                "terms and corrections added",
                "MPJPE (mm)",
                &xs,
                &curves(&rows),
                Some(3.0 * rows.last().map_or(100.0, |(_, sc)| sc.kept_average())),
            ),
        )?;
        plots.ablation = Some(name(&p));
    }
    if let Some(ranges) = &s.depth_range {
        let p = sibling(path, "-depth-range.svg");
        let xs: Vec<String> = ranges.iter().map(|(t, _)| format!("{t}")).collect();
        let mut series: Vec<(String, Vec<f64>)> = actions
            .iter()
            .map(|a| {
                (
                    a.clone(),
                    ranges
                        .iter()
                        .map(|(_, (_, per, _))| {
                            per.iter().find(|(b, _)| b == a).map_or(f64::NAN, |(_, v)| *v)
                        })
                        .collect(),
                )
            })
            .collect();
        series.push(("average".into(), ranges.iter().map(|(_, (avg, _, _))| *avg).collect()));
        write_atomic(
            &p,
            &plot::lines(
                "Depth-range sensitivity (Figure 17)",
                "depth range T (m)",
                "MPJPE (mm)",
                &xs,
                &series,
                None,
            ),
        )?;
        plots.depth_range = Some(name(&p));
    }
    if let Some(depths) = s.initial_depth {
        let p = sibling(path, "-initial-depth.svg");
        let rows: Vec<(String, &Scores)> =
            depths.iter().map(|(d, sc)| (format!("{d}"), sc)).collect();
        let xs: Vec<String> = rows.iter().map(|(n, _)| n.clone()).collect();
        write_atomic(
            &p,
            &plot::lines(
                "Initial-depth sensitivity (Figure 18)",
                "supposed depth d_s (m)",
                "MPJPE (mm)",
                &xs,
                &curves(&rows),
                None,
            ),
        )?;
        plots.initial_depth = Some(name(&p));
    }
    write_atomic(&sibling(path, ".md"), &markdown(s, Some(&plots)))?;
    let text = serde_json::to_string_pretty(&json(s)).map_err(|e| e.to_string())?;
    write_atomic(path, &text)
}

/// A bone named by its parent and child joints, e.g. `Neck-Head`.
fn bone_name(child: Joint) -> String {
    match child.parent() {
        Some(p) => format!("{}-{}", p.name(), child.name()),
        None => child.name().to_string(),
    }
}
