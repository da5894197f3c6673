//! Objective steering metrics: extraction blocks (loops, harmonics, frequency response,
//! FMVSS 126 post-processing) and the 32-metric catalogue. Works on `Trace`s only.
