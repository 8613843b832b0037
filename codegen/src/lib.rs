//! Symbolic system → Rust kernel source (filled by the code-generation issue).
