//! Why a derived parameter is not finite, from its name and its value. Model_spec's
//! run-time check uses it and every generated kernel carries this text verbatim (as its
//! `mod __domain`), so a kernel and the run time say the same thing.

/// Why the derived parameter `derived` (named `sqrt(…)`, `sin(…)`, `cos(…)` or `inv(…)`)
/// has the non-finite `value`: an overflow is not a domain error, so the two are told
/// apart where the value tells them (√ of +∞ is +∞, of a negative NaN; 1/0 is ±∞).
pub fn reason(derived: &str, value: f64) -> &'static str {
    let is = |func: &str| derived.len() > func.len() && derived.starts_with(func) && derived.as_bytes()[func.len()] == b'(';
    if is("sqrt") {
        if value == f64::INFINITY {
            "its argument overflowed: the values are too large for f64"
        } else {
            "its argument is negative, or not a number (an overflow inside it)"
        }
    } else if is("inv") {
        if value.is_infinite() {
            "its argument is zero, or so small that its reciprocal overflows"
        } else {
            "its argument is not a number (an overflow inside it)"
        }
    } else {
        "its argument is beyond ±1e6 rad, or overflowed"
    }
}
