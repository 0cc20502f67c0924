//! The paper's published numbers (Sun et al., Sensors 2022), printed beside
//! ours. They are for the test subjects S9 and S11 (and CPN detections where
//! a table says so); ../shared holds the training subjects, so they are a
//! reference, not a like-for-like comparison.

/// Table 6, "Ours": Eq. 37 MPJPE per action from given 2D, mm.
pub(crate) const MPJPE_MM: [(&str, f64); 6] = [
    ("Directions", 76.7),
    ("Discussion", 94.7),
    ("Eating", 60.7),
    ("Posing", 83.9),
    ("Sitting", 72.8),
    ("SittingDown", 97.6),
];

/// Table 6, the average.
pub(crate) const MPJPE_AVERAGE_MM: f64 = 78.4;

/// Table 5: Eq. 36 success per correction and the average.
pub(crate) const CORRECTION_SUCCESS: [(&str, f64); 6] = [
    ("left_leg", 0.844),
    ("right_leg", 0.946),
    ("neck", 0.754),
    ("left_arm", 0.846),
    ("right_arm", 0.800),
    ("average", 0.838),
];

/// Figure 14: orientation accuracy, ground-truth 2D and CPN detections.
pub(crate) const ORIENTATION_GT: f64 = 0.954;
/// Figure 14, CPN detections.
pub(crate) const ORIENTATION_DETECTED: f64 = 0.923;

/// Tables 2 and 3: mean bone proportion error (Eq. 30), CPN and ground-truth 2D.
pub(crate) const PROPORTION_ERROR_DETECTED: f64 = 0.032;
/// Table 3, ground-truth 2D.
pub(crate) const PROPORTION_ERROR_GT: f64 = 0.012;

/// Table 2 (CPN detections) per subject; the paper lists the training subjects too.
pub(crate) const PROPORTION_DETECTED_PER_SUBJECT: [(&str, f64); 7] = [
    ("S1", 0.027),
    ("S5", 0.038),
    ("S6", 0.035),
    ("S7", 0.038),
    ("S8", 0.018),
    ("S9", 0.023),
    ("S11", 0.045),
];

/// Table 3 (ground-truth 2D) per subject.
pub(crate) const PROPORTION_GT_PER_SUBJECT: [(&str, f64); 7] = [
    ("S1", 0.013),
    ("S5", 0.011),
    ("S6", 0.009),
    ("S7", 0.017),
    ("S8", 0.010),
    ("S9", 0.008),
    ("S11", 0.012),
];

/// Table 4: bone length error (Eq. 31), mm, CPN detections per subject.
pub(crate) const LENGTH_DETECTED_PER_SUBJECT: [(&str, f64); 7] =
    [("S1", 10.1), ("S5", 6.0), ("S6", 6.7), ("S7", 7.3), ("S8", 7.1), ("S9", 10.2), ("S11", 12.3)];

/// Table 4, ground-truth 2D per subject.
pub(crate) const LENGTH_GT_PER_SUBJECT: [(&str, f64); 7] =
    [("S1", 4.8), ("S5", 2.6), ("S6", 3.8), ("S7", 4.5), ("S8", 3.7), ("S9", 5.1), ("S11", 5.7)];

/// Table 4 averages, CPN and ground truth.
pub(crate) const LENGTH_ERROR_DETECTED_MM: f64 = 8.5;
/// Table 4, ground truth.
pub(crate) const LENGTH_ERROR_GT_MM: f64 = 4.3;

/// The paper's value for `subject` in a per-subject table, if it has one.
pub(crate) fn per_subject(table: &[(&str, f64)], subject: &str) -> Option<f64> {
    table.iter().find(|(s, _)| *s == subject).map(|(_, v)| *v)
}

/// Figure 17: MPJPE at the smallest and largest depth range, mm.
pub(crate) const DEPTH_RANGE_MM: [(f64, f64); 2] = [(0.3, 78.4), (2.0, 127.4)];

/// Table 7: frames per second.
pub(crate) const FPS: f64 = 32.0;

/// The paper's MPJPE for an action, if Table 6 has it.
pub(crate) fn mpjpe(action: &str) -> Option<f64> {
    MPJPE_MM.iter().find(|(a, _)| *a == action).map(|(_, v)| *v)
}
