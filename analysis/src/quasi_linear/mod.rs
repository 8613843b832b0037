//! Stability of a model with friction, harmonically linearised at a stated amplitude: the
//! report's "quasi-linear" analysis ("non-linear frictional damping approximated by
//! frequency and amplitude dependent coefficients").
//!
//! An oscillation q = Re(φ·e^{λt}), λ = σ + jω, whose reference combination r·q has
//! amplitude A moves each friction element's Δ with amplitude X_e = A·|∂Δ_e/∂q·φ| / |r·φ|;
//! the element becomes the viscous damper c_e = 4F_e/(π ω X_e) (its describing function),
//! and the mode is that of the damped system. The mode and its dampers are solved together
//! as one balance, (λ²M + λ(C + Σ c_e g_e g_eᵀ) + K)φ = 0 with r·φ = A, by Newton's method
//! with its exact Jacobian (`Balance`): each oscillatory mode of the system without
//! friction that moves the reference is followed from zero friction to the full
//! magnitudes by pseudo-arclength continuation (which passes folds), and the modes found
//! at one speed are followed to the next. The growth rate at (V, A) is the largest σ of
//! the consistent modes; where it is positive the oscillation of amplitude A grows, where
//! negative it decays; its zeros are the speeds of the limit cycles of amplitude A. An
//! element's damper saturates at a lock of `LOCK`·|λ|·m_e (rigid to about 1/LOCK); a
//! mode that cannot be followed is reported, not dropped.
//!
//! An amplitude-dependent parameter of a coordinate other than the reference (each
//! truck's conicity of its own lateral amplitude, say) is solved in the balance the same
//! way ([`QuasiLinear::with_laws`]): at its coordinate's amplitude in the mode,
//! X = A·|w·φ|/|r·φ|, it takes its table's value p(X), the matrices being affine in it
//! (their exact derivative ∂/∂p from the kernel, checked constant over the table).

mod balance;
mod mode;
mod model;
mod scan;
mod solver;

pub use mode::{AtAmplitude, QuasiMode, one_coordinate};
pub use model::{AtSpeed, MAX_AMPLITUDE, MIN_AMPLITUDE, QuasiLinear, check_amplitude};
pub use scan::{QuasiBand, QuasiMap, scan, scan_from};
