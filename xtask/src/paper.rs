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

/// Figure 17: MPJPE at the smallest and largest depth range, mm.
pub(crate) const DEPTH_RANGE_MM: [(f64, f64); 2] = [(0.3, 78.4), (2.0, 127.4)];

/// Table 7: frames per second.
pub(crate) const FPS: f64 = 32.0;

/// The paper's MPJPE for an action, if Table 6 has it.
pub(crate) fn mpjpe(action: &str) -> Option<f64> {
    MPJPE_MM.iter().find(|(a, _)| *a == action).map(|(_, v)| *v)
}
