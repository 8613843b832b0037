//! Frequency response H(jω) = Z(jω)⁻¹ B(jω), Z = K − ω²M + jωC, B = B0 + jωB1.
//!
//! [`FrfWorkspace`] owns every buffer, so a sweep allocates nothing per point. Each point
//! is one Gaussian elimination with partial pivoting of the augmented matrix [Z | B]
//! (all right-hand sides eliminated together, rows stored as separate real and imaginary
//! arrays so the inner loops are contiguous and vectorize), skipping exact zeros (the
//! lateral and vertical blocks of a vehicle model are sparse), then a row-oriented back
//! substitution across all right-hand sides at once.

use super::{AnalysisError, Complex, Outputs, System};

/// Reusable buffers and the model's matrices for repeated H(jω) evaluations.
#[derive(Debug, Clone)]
pub struct FrfWorkspace {
    n: usize,
    cols: Vec<usize>,
    m: Vec<f64>,
    c: Vec<f64>,
    k: Vec<f64>,
    b0: Vec<f64>,
    b1: Vec<f64>,
    w_re: Vec<f64>,
    w_im: Vec<f64>,
    inv_re: Vec<f64>,
    inv_im: Vec<f64>,
    h_re: Vec<f64>,
    h_im: Vec<f64>,
}

/// H(jω) for the workspace's input columns: `get(i, j)` is coordinate i per input `cols[j]`.
#[derive(Debug, Clone, Copy)]
pub struct Frf<'a> {
    n: usize,
    nc: usize,
    re: &'a [f64],
    im: &'a [f64],
}

impl Frf<'_> {
    /// Entry (coordinate `i`, `j`-th selected input).
    pub fn get(&self, i: usize, j: usize) -> Complex<f64> {
        Complex::new(self.re[i * self.nc + j], self.im[i * self.nc + j])
    }
    /// Rows (coordinates).
    pub fn rows(&self) -> usize {
        self.n
    }
    /// Columns (selected inputs).
    pub fn cols(&self) -> usize {
        self.nc
    }
}

impl FrfWorkspace {
    /// A workspace for all inputs of `sys`.
    pub fn new(sys: &System) -> FrfWorkspace {
        FrfWorkspace::for_inputs(sys, &(0..sys.nu()).collect::<Vec<_>>())
    }

    /// A workspace for a subset of the inputs (columns of B), in the given order.
    pub fn for_inputs(sys: &System, cols: &[usize]) -> FrfWorkspace {
        let n = sys.n();
        let nc = cols.len();
        let row_major = |a: &nalgebra::DMatrix<f64>| {
            (0..a.nrows()).flat_map(|i| (0..a.ncols()).map(move |j| (i, j))).map(|(i, j)| a[(i, j)]).collect::<Vec<_>>()
        };
        let pick = |b: &nalgebra::DMatrix<f64>| (0..n).flat_map(|i| cols.iter().map(move |&j| b[(i, j)])).collect::<Vec<_>>();
        let width = n + nc;
        FrfWorkspace {
            n,
            cols: cols.to_vec(),
            m: row_major(&sys.m),
            c: row_major(&sys.c),
            k: row_major(&sys.k),
            b0: pick(&sys.b0),
            b1: pick(&sys.b1),
            w_re: vec![0.0; n * width],
            w_im: vec![0.0; n * width],
            inv_re: vec![0.0; n],
            inv_im: vec![0.0; n],
            h_re: vec![0.0; n * nc],
            h_im: vec![0.0; n * nc],
        }
    }

    /// The selected input columns.
    pub fn inputs(&self) -> &[usize] {
        &self.cols
    }

    /// H(jω) at `omega` rad/s.
    pub fn solve(&mut self, omega: f64) -> Result<Frf<'_>, AnalysisError> {
        let (n, nc) = (self.n, self.cols.len());
        let width = n + nc;
        let w2 = omega * omega;
        // Fill [Z | B].
        for i in 0..n {
            let row = i * width;
            for j in 0..n {
                self.w_re[row + j] = self.k[i * n + j] - w2 * self.m[i * n + j];
                self.w_im[row + j] = omega * self.c[i * n + j];
            }
            for j in 0..nc {
                self.w_re[row + n + j] = self.b0[i * nc + j];
                self.w_im[row + n + j] = omega * self.b1[i * nc + j];
            }
        }
        // Forward elimination with partial pivoting.
        for p in 0..n {
            let mut best = p;
            let mut best_mag = -1.0;
            for i in p..n {
                let (re, im) = (self.w_re[i * width + p], self.w_im[i * width + p]);
                let mag = re * re + im * im;
                if mag > best_mag {
                    best_mag = mag;
                    best = i;
                }
            }
            let f_hz = omega / (2.0 * std::f64::consts::PI);
            if !best_mag.is_finite() {
                return Err(AnalysisError::Overflow(format!("Z(jω) = K − ω²M + jωC at {f_hz:.6e} Hz")));
            }
            if best_mag <= 0.0 {
                return Err(AnalysisError::Singular { frequency_hz: f_hz });
            }
            if best != p {
                for j in p..width {
                    self.w_re.swap(p * width + j, best * width + j);
                    self.w_im.swap(p * width + j, best * width + j);
                }
            }
            let (pr, pi) = (self.w_re[p * width + p], self.w_im[p * width + p]);
            let (ir, ii) = (pr / best_mag, -pi / best_mag);
            self.inv_re[p] = ir;
            self.inv_im[p] = ii;
            let (head_re, tail_re) = self.w_re.split_at_mut((p + 1) * width);
            let (head_im, tail_im) = self.w_im.split_at_mut((p + 1) * width);
            let prow_re = &head_re[p * width + p + 1..p * width + width];
            let prow_im = &head_im[p * width + p + 1..p * width + width];
            for r in 0..(n - p - 1) {
                let base = r * width;
                let (ar, ai) = (tail_re[base + p], tail_im[base + p]);
                if ar == 0.0 && ai == 0.0 {
                    continue; // nothing to eliminate: sparse rows stay cheap
                }
                let (fr, fi) = (ar * ir - ai * ii, ar * ii + ai * ir);
                let row_re = &mut tail_re[base + p + 1..base + width];
                let row_im = &mut tail_im[base + p + 1..base + width];
                for ((xr, xi), (&br, &bi)) in row_re.iter_mut().zip(row_im.iter_mut()).zip(prow_re.iter().zip(prow_im)) {
                    *xr -= fr * br - fi * bi;
                    *xi -= fr * bi + fi * br;
                }
            }
        }
        // Back substitution, one row of all right-hand sides at a time.
        for i in (0..n).rev() {
            let row = i * width;
            let (hi_re, lo_re) = self.h_re.split_at_mut((i + 1) * nc);
            let (hi_im, lo_im) = self.h_im.split_at_mut((i + 1) * nc);
            let out_re = &mut hi_re[i * nc..];
            let out_im = &mut hi_im[i * nc..];
            out_re.copy_from_slice(&self.w_re[row + n..row + width]);
            out_im.copy_from_slice(&self.w_im[row + n..row + width]);
            for j in (i + 1)..n {
                let (ar, ai) = (self.w_re[row + j], self.w_im[row + j]);
                if ar == 0.0 && ai == 0.0 {
                    continue;
                }
                let off = (j - i - 1) * nc;
                let xr = &lo_re[off..off + nc];
                let xi = &lo_im[off..off + nc];
                for ((or, oi), (&br, &bi)) in out_re.iter_mut().zip(out_im.iter_mut()).zip(xr.iter().zip(xi)) {
                    *or -= ar * br - ai * bi;
                    *oi -= ar * bi + ai * br;
                }
            }
            let (ir, ii) = (self.inv_re[i], self.inv_im[i]);
            for (or, oi) in out_re.iter_mut().zip(out_im.iter_mut()) {
                let (r, m) = (*or, *oi);
                *or = r * ir - m * ii;
                *oi = r * ii + m * ir;
            }
        }
        Ok(Frf { n, nc, re: &self.h_re, im: &self.h_im })
    }
}

/// `n` frequencies from `f0` to `f1` Hz, evenly spaced on a log scale.
pub fn log_sweep(f0: f64, f1: f64, n: usize) -> Result<Vec<f64>, AnalysisError> {
    if !(f0 > 0.0 && f1 > f0 && n >= 2 && f1.is_finite()) {
        return Err(AnalysisError::OutOfRange(format!("a log sweep needs 0 < f0 < f1 and at least 2 points (got {f0}, {f1}, {n})")));
    }
    let (a, b) = (f0.ln(), f1.ln());
    Ok((0..n).map(|i| (a + (b - a) * i as f64 / (n - 1) as f64).exp()).collect())
}

/// `n` frequencies from `f0` to `f1` Hz, evenly spaced.
pub fn linear_sweep(f0: f64, f1: f64, n: usize) -> Result<Vec<f64>, AnalysisError> {
    if !(f0 >= 0.0 && f1 > f0 && n >= 2 && f1.is_finite()) {
        return Err(AnalysisError::OutOfRange(format!("a linear sweep needs 0 ≤ f0 < f1 and at least 2 points (got {f0}, {f1}, {n})")));
    }
    Ok((0..n).map(|i| f0 + (f1 - f0) * i as f64 / (n - 1) as f64).collect())
}

/// Frequency responses of named rows (coordinates or model outputs) to named inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct Response {
    /// Frequencies, Hz.
    pub freqs: Vec<f64>,
    /// `(row, input, unit of row per unit of input)`, row-major.
    pub pairs: Vec<(String, String, String)>,
    /// H at each frequency, per pair.
    pub h: Vec<Vec<Complex<f64>>>,
}

/// A row of a frequency response.
pub(crate) enum Row {
    /// A coordinate.
    Coord(usize),
    /// A model output.
    Output(usize),
}

/// Solves Z(jω) H = B at each frequency for the named inputs and rows, each row a
/// coordinate or one of the model's `output`s (`outs`): an output's response is
/// Σᵢ (C_q + jω C_v − ω² C_a)ᵢ Hᵢ + D. A negative or non-finite frequency is refused by name.
pub fn response(sys: &System, outs: &Outputs, inputs: &[String], rows: &[String], freqs: Vec<f64>) -> Result<Response, AnalysisError> {
    if let Some(f) = freqs.iter().find(|f| !(f.is_finite() && **f >= 0.0)) {
        return Err(AnalysisError::OutOfRange(format!("frequencies must be finite and not negative, got {f} Hz")));
    }
    crate::distinct("inputs", inputs)?;
    crate::distinct("rows", rows)?;
    let cols: Vec<usize> = inputs.iter().map(|i| sys.input(i)).collect::<Result<_, _>>()?;
    let rows = resolve_rows(sys, outs, rows)?;
    let mut ws = FrfWorkspace::for_inputs(sys, &cols);
    let mut h: Vec<Vec<Complex<f64>>> = vec![Vec::with_capacity(freqs.len()); cols.len() * rows.len()];
    for &f in &freqs {
        let omega = 2.0 * std::f64::consts::PI * f;
        let frf = ws.solve(omega)?;
        for (a, r) in rows.iter().enumerate() {
            for (b, &col) in cols.iter().enumerate() {
                h[a * cols.len() + b].push(row_value(r, outs, omega, col, &|i| frf.get(i, b)));
            }
        }
    }
    let pairs = pairs(sys, outs, &rows, &cols);
    Ok(Response { freqs, pairs, h })
}

/// Each named row as a coordinate or an output (a coordinate's name first).
pub(crate) fn resolve_rows(sys: &System, outs: &Outputs, rows: &[String]) -> Result<Vec<Row>, AnalysisError> {
    rows.iter()
        .map(|o| match (sys.coord(o), outs.index(o)) {
            (Ok(i), _) => Ok(Row::Coord(i)),
            (Err(_), Some(k)) => Ok(Row::Output(k)),
            (Err(e), None) => {
                Err(if outs.names.is_empty() { e } else { AnalysisError::UnknownName { kind: "coordinate or output", name: o.clone() } })
            }
        })
        .collect()
}

/// A row's response per unit of input `col` from the coordinates' responses `x(i)`: an
/// output's is Σᵢ (C_q + jω C_v − ω² C_a)ᵢ xᵢ + D.
pub(crate) fn row_value(r: &Row, outs: &Outputs, omega: f64, col: usize, x: &dyn Fn(usize) -> Complex<f64>) -> Complex<f64> {
    match *r {
        Row::Coord(i) => x(i),
        Row::Output(k) => {
            (0..outs.cq.ncols())
                .map(|i| Complex::new(outs.cq[(k, i)] - omega * omega * outs.ca[(k, i)], omega * outs.cv[(k, i)]) * x(i))
                .sum::<Complex<f64>>()
                + outs.d[(k, col)]
        }
    }
}

/// `(row, input, unit per unit)` of every row–input pair, row-major.
pub(crate) fn pairs(sys: &System, outs: &Outputs, rows: &[Row], cols: &[usize]) -> Vec<(String, String, String)> {
    let unit = |r: &Row| match *r {
        Row::Coord(i) => (sys.coords[i].clone(), sys.coord_units[i].clone()),
        Row::Output(k) => (outs.names[k].clone(), outs.units[k].clone()),
    };
    rows.iter()
        .flat_map(|r| cols.iter().map(move |&c| (r, c)))
        .map(|(r, c)| {
            let (name, u) = unit(r);
            (name, sys.inputs[c].clone(), format!("{u}/{}", sys.input_units[c]))
        })
        .collect()
}

/// Unwrapped phase in degrees: no jumps of 360° between neighbouring frequencies.
pub fn unwrapped_phase_deg(h: &[Complex<f64>]) -> Vec<f64> {
    let mut out = Vec::with_capacity(h.len());
    let mut offset = 0.0;
    let mut last: Option<f64> = None;
    for c in h {
        let p = c.arg().to_degrees();
        if let Some(prev) = last {
            let q = p + offset;
            offset += -360.0 * ((q - prev) / 360.0).round();
        }
        let q = p + offset;
        out.push(q);
        last = Some(q);
    }
    out
}
