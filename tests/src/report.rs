//! Independent hand transcription of the report's final equations of motion
//! (FRA, *Freight Car Truck Design Optimization*, Vol. V, §4 "Recapitulation"):
//! (96)–(101), (56), (102), (70), (72), (92), (93), (95).
//!
//! Written from the report, not from the DSL: each row is the printed equation moved
//! into the form Z(s)·q = B(s)·u, as polynomial coefficients in s (degree ≤ 2) for
//! every coordinate and input. The report is an OCR transcription and also carries
//! genuine misprints; [`Form::printed`] keeps the literal printed form, [`Form::corrected`]
//! applies every [`Erratum`], and each correction is justified in docs/ERRATA.md and
//! shown by a test in tests/tests/freight_car.rs.

use kernels::generated::freight_car_13dof::Params;

/// Coordinates, in NOMENCLATURE order.
pub const N: usize = 13;
/// Inputs, in NOMENCLATURE order.
pub const NU: usize = 24;

pub const Y_SF: usize = 0;
pub const Y_SA: usize = 1;
pub const PSI_SF: usize = 2;
pub const PSI_SA: usize = 3;
pub const PSI_BF: usize = 4;
pub const PSI_BA: usize = 5;
pub const THETA_F: usize = 6;
pub const THETA_A: usize = 7;
pub const PSI_C: usize = 8;
pub const Y_C: usize = 9;
pub const Z_F: usize = 10;
pub const Z_A: usize = 11;
pub const ALPHA: usize = 12;

/// Input index of the vertical wheel position z1 … z8.
pub const fn z(i: usize) -> usize {
    i - 1
}
/// Lateral forces F9…F12 of the fore (`aft == false`) or aft truck.
pub const fn f_lat(i: usize, aft: bool) -> usize {
    8 + (i - 9) + if aft { 4 } else { 0 }
}
/// Longitudinal forces F13…F16 of the fore or aft truck.
pub const fn f_lon(i: usize, aft: bool) -> usize {
    16 + (i - 13) + if aft { 4 } else { 0 }
}

/// A misprint or inconsistency of the printed equations (see docs/ERRATA.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Erratum {
    /// (97): the ψ_c term is printed with the fore truck's C_lf, K_lf instead of C_la, K_la.
    Eq97AftSubscript,
    /// (49): z_wf printed as (z1+z2+z3+z4)/b; the average of four wheel heights is /4.
    Eq49Average,
    /// (93), §4 print: "(ℓ/2)(C_sa + K_sa)" lacks the s of the damping term (§3.2.4 has it).
    Eq93MissingS,
    /// (92), (93): damping omitted from the θ and input terms (C_d, C_s of the same springs).
    Eq92Eq93Damping,
    /// (95): right side printed as −(C_df s + K_df)(θ_A + θ_F): missing b/2 and the aft C_da, K_da.
    Eq95RollInputs,
}

impl Erratum {
    /// Every erratum, in the order of docs/ERRATA.md.
    pub const ALL: [Erratum; 5] =
        [Erratum::Eq97AftSubscript, Erratum::Eq49Average, Erratum::Eq93MissingS, Erratum::Eq92Eq93Damping, Erratum::Eq95RollInputs];

    /// The report rows (equation numbers) whose coefficients the erratum changes.
    pub fn rows(self) -> &'static [&'static str] {
        match self {
            Erratum::Eq97AftSubscript => &["97"],
            Erratum::Eq49Average => &["56", "102", "92", "93", "95"],
            Erratum::Eq93MissingS => &["93"],
            Erratum::Eq92Eq93Damping => &["92", "93"],
            Erratum::Eq95RollInputs => &["95"],
        }
    }
}

/// Which errata are corrected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Form {
    fixed: [bool; 5],
}

impl Form {
    /// The equations as printed (OCR read as intended, misprints kept).
    pub fn printed() -> Form {
        Form { fixed: [false; 5] }
    }
    /// Every erratum corrected.
    pub fn corrected() -> Form {
        Form { fixed: [true; 5] }
    }
    /// This form with one erratum corrected.
    pub fn with(mut self, e: Erratum) -> Form {
        self.fixed[Erratum::ALL.iter().position(|x| *x == e).unwrap_or(0)] = true;
        self
    }
    /// This form with one erratum left as printed.
    pub fn without(mut self, e: Erratum) -> Form {
        self.fixed[Erratum::ALL.iter().position(|x| *x == e).unwrap_or(0)] = false;
        self
    }
    fn fixes(&self, e: Erratum) -> bool {
        self.fixed[Erratum::ALL.iter().position(|x| *x == e).unwrap_or(0)]
    }
}

/// Coefficients of s⁰, s¹, s².
pub type S = [f64; 3];

/// A coordinate or an input.
#[derive(Debug, Clone, Copy)]
pub enum V {
    /// Coordinate index.
    Q(usize),
    /// Input index.
    U(usize),
}

/// One equation: Σ_j q[j](s)·q_j = Σ_k u[k](s)·u_k.
#[derive(Debug, Clone)]
pub struct Row {
    /// Equation number in the report.
    pub eq: &'static str,
    /// Coefficients of the coordinates.
    pub q: [S; N],
    /// Coefficients of the inputs.
    pub u: [S; NU],
}

impl Row {
    fn new(eq: &'static str) -> Row {
        Row { eq, q: [[0.0; 3]; N], u: [[0.0; 3]; NU] }
    }

    /// Adds c(s)·Σ k·v to the left side.
    fn lhs(&mut self, c: S, combo: &[(f64, V)]) {
        self.side(c, combo, 1.0);
    }

    /// Adds c(s)·Σ k·v to the right side.
    fn rhs(&mut self, c: S, combo: &[(f64, V)]) {
        self.side(c, combo, -1.0);
    }

    fn side(&mut self, c: S, combo: &[(f64, V)], sign: f64) {
        for &(k, v) in combo {
            for (p, cp) in c.iter().enumerate() {
                match v {
                    Q(j) => self.q[j][p] += sign * k * cp,
                    U(j) => self.u[j][p] -= sign * k * cp,
                }
            }
        }
    }
}

/// `C s + K`
fn cs(c: f64, k: f64) -> S {
    [k, c, 0.0]
}
/// `M s²`
fn ms(m: f64) -> S {
    [0.0, 0.0, m]
}
/// a constant
fn k0(k: f64) -> S {
    [k, 0.0, 0.0]
}
fn scale(s: S, f: f64) -> S {
    [s[0] * f, s[1] * f, s[2] * f]
}

use V::{Q, U};

/// The thirteen rows in the report's order: 96, 97, 98, 99, 100, 101, 56, 102, 70, 72, 92, 93, 95.
pub fn rows(p: &Params, form: Form) -> Vec<Row> {
    // Sums and differences of the vertical spring groups (39a)–(40b).
    let (k_sf, k_df, c_sf, c_df) = (p.K_ef + p.K_of, p.K_ef - p.K_of, p.C_ef + p.C_of, p.C_ef - p.C_of);
    let (k_sa, k_da, c_sa, c_da) = (p.K_ea + p.K_oa, p.K_ea - p.K_oa, p.C_ea + p.C_oa, p.C_ea - p.C_oa);
    let b = p.b;
    // θ_F (48): roll angle of the wheel inputs, fore; θ_A likewise aft.
    let theta_in = |o1: usize, o2: usize, e1: usize, e2: usize| {
        let r = 1.0 / (2.0 * b);
        [(r, U(z(o1))), (r, U(z(o2))), (-r, U(z(e1))), (-r, U(z(e2)))]
    };
    let theta_ff = theta_in(1, 3, 2, 4);
    let theta_aa = theta_in(5, 7, 6, 8);
    // z_w (49): average vertical input; printed with /b.
    let avg = if form.fixes(Erratum::Eq49Average) { 0.25 } else { 1.0 / b };
    let zw = |i: usize| [(avg, U(z(i))), (avg, U(z(i + 1))), (avg, U(z(i + 2))), (avg, U(z(i + 3)))];
    let (z_wf, z_wa) = (zw(1), zw(5));
    let neg = |c: &[(f64, V)]| c.iter().map(|&(k, v)| (-k, v)).collect::<Vec<_>>();

    let (cs_lf, cs_la) = (cs(p.C_lf, p.K_lf), cs(p.C_la, p.K_la));
    let mut out = Vec::with_capacity(N);

    // (96)
    let mut r = Row::new("96");
    r.lhs([p.K_lf, p.C_lf, p.m_s], &[(1.0, Q(Y_SF))]);
    r.lhs(scale(cs_lf, -1.0), &[(1.0, Q(Y_C))]);
    r.lhs(scale(cs_lf, -p.x_f), &[(1.0, Q(PSI_C))]);
    r.lhs(scale(cs_lf, p.h), &[(1.0, Q(THETA_F))]);
    r.rhs(k0(1.0), &[(1.0, U(f_lat(9, false))), (-1.0, U(f_lat(10, false))), (1.0, U(f_lat(11, false))), (-1.0, U(f_lat(12, false)))]);
    out.push(r);

    // (97): printed with (C_lf s + K_lf) on x_a ψ_c.
    let mut r = Row::new("97");
    r.lhs([p.K_la, p.C_la, p.m_s], &[(1.0, Q(Y_SA))]);
    r.lhs(scale(cs_la, -1.0), &[(1.0, Q(Y_C))]);
    let yaw = if form.fixes(Erratum::Eq97AftSubscript) { cs_la } else { cs_lf };
    r.lhs(scale(yaw, p.x_a), &[(1.0, Q(PSI_C))]);
    r.lhs(scale(cs_la, p.h), &[(1.0, Q(THETA_A))]);
    r.rhs(k0(1.0), &[(1.0, U(f_lat(9, true))), (-1.0, U(f_lat(10, true))), (1.0, U(f_lat(11, true))), (-1.0, U(f_lat(12, true)))]);
    out.push(r);

    // (98), (99)
    for (eq, psi_s, psi_b, c_b, k_b, aft) in [("98", PSI_SF, PSI_BF, p.C_bf, p.K_bf, false), ("99", PSI_SA, PSI_BA, p.C_ba, p.K_ba, true)] {
        let mut r = Row::new(eq);
        r.lhs([k_b, c_b, p.J_s], &[(1.0, Q(psi_s))]);
        r.lhs(cs(-c_b, -k_b), &[(1.0, Q(psi_b))]);
        r.rhs(k0(p.a / 2.0), &[(1.0, U(f_lat(9, aft))), (-1.0, U(f_lat(10, aft))), (-1.0, U(f_lat(11, aft))), (1.0, U(f_lat(12, aft)))]);
        out.push(r);
    }

    // (100), (101)
    for (eq, psi_b, psi_s, c_b, k_b, c_c, k_c, aft) in
        [("100", PSI_BF, PSI_SF, p.C_bf, p.K_bf, p.C_cf, p.K_cf, false), ("101", PSI_BA, PSI_SA, p.C_ba, p.K_ba, p.C_ca, p.K_ca, true)]
    {
        let mut r = Row::new(eq);
        r.lhs([k_b + k_c, c_b + c_c, p.J_b], &[(1.0, Q(psi_b))]);
        r.lhs(cs(-c_b, -k_b), &[(1.0, Q(psi_s))]);
        r.lhs(cs(-c_c, -k_c), &[(1.0, Q(PSI_C))]);
        r.rhs(k0(p.w / 2.0), &[(1.0, U(f_lon(15, aft))), (-1.0, U(f_lon(16, aft))), (1.0, U(f_lon(14, aft))), (-1.0, U(f_lon(13, aft)))]);
        out.push(r);
    }

    // (56): J_f s² θ_f = (C_r s + K_r)(θ_a − θ_f) + (C_lf s + K_lf) h (y_c + x_f ψ_c − y_sf − h θ_f)
    //        + b²/4 [(C_sf s + K_sf)(θ_F − θ_f) + (C_df s + K_df)(z_f − z_wf)/(b/2)]
    let mut r = Row::new("56");
    r.lhs(ms(p.J_rf), &[(1.0, Q(THETA_F))]);
    r.rhs(cs(p.C_r, p.K_r), &[(1.0, Q(THETA_A)), (-1.0, Q(THETA_F))]);
    r.rhs(scale(cs_lf, p.h), &[(1.0, Q(Y_C)), (p.x_f, Q(PSI_C)), (-1.0, Q(Y_SF)), (-p.h, Q(THETA_F))]);
    r.rhs(scale(cs(c_sf, k_sf), b * b / 4.0), &theta_ff);
    r.rhs(scale(cs(c_sf, k_sf), b * b / 4.0), &[(-1.0, Q(THETA_F))]);
    r.rhs(scale(cs(c_df, k_df), b / 2.0), &[(1.0, Q(Z_F))]);
    r.rhs(scale(cs(c_df, k_df), b / 2.0), &neg(&z_wf));
    out.push(r);

    // (102)
    let mut r = Row::new("102");
    r.lhs(ms(p.J_ra), &[(1.0, Q(THETA_A))]);
    r.rhs(cs(p.C_r, p.K_r), &[(1.0, Q(THETA_F)), (-1.0, Q(THETA_A))]);
    r.rhs(scale(cs_la, p.h), &[(1.0, Q(Y_C)), (-p.x_a, Q(PSI_C)), (-1.0, Q(Y_SA)), (-p.h, Q(THETA_A))]);
    r.rhs(scale(cs(c_sa, k_sa), b * b / 4.0), &theta_aa);
    r.rhs(scale(cs(c_sa, k_sa), b * b / 4.0), &[(-1.0, Q(THETA_A))]);
    r.rhs(scale(cs(c_da, k_da), b / 2.0), &[(1.0, Q(Z_A))]);
    r.rhs(scale(cs(c_da, k_da), b / 2.0), &neg(&z_wa));
    out.push(r);

    // (70): m_c s² y_c = (C_lf s + K_lf)(−y_c − x_f ψ_c + h θ_f + y_sf) + (C_la s + K_la)(−y_c + x_a ψ_c + h θ_a + y_sa)
    //        − (x_df/d ψ_c + y_c/d) D_f + (x_da/d ψ_c − y_c/d) D_a
    let lat_f = [(-1.0, Q(Y_C)), (-p.x_f, Q(PSI_C)), (p.h, Q(THETA_F)), (1.0, Q(Y_SF))];
    let lat_a = [(-1.0, Q(Y_C)), (p.x_a, Q(PSI_C)), (p.h, Q(THETA_A)), (1.0, Q(Y_SA))];
    let draw_f = [(p.x_df / p.d, Q(PSI_C)), (1.0 / p.d, Q(Y_C))];
    let draw_a = [(p.x_da / p.d, Q(PSI_C)), (-1.0 / p.d, Q(Y_C))];
    let mut r = Row::new("70");
    r.lhs(ms(p.m_c), &[(1.0, Q(Y_C))]);
    r.rhs(cs_lf, &lat_f);
    r.rhs(cs_la, &lat_a);
    r.rhs(k0(-p.D_f), &draw_f);
    r.rhs(k0(p.D_a), &draw_a);
    out.push(r);

    // (72): J_c s² ψ_c = x_f (…)_f − x_a (…)_a + (C_cf s + K_cf)(ψ_bf − ψ_c) + (C_ca s + K_ca)(ψ_ba − ψ_c)
    //        − x_df (x_df/d ψ_c + y_c/d) D_f − x_da (x_da/d ψ_c − y_c/d) D_a
    let mut r = Row::new("72");
    r.lhs(ms(p.J_c), &[(1.0, Q(PSI_C))]);
    r.rhs(scale(cs_lf, p.x_f), &lat_f);
    r.rhs(scale(cs_la, -p.x_a), &lat_a);
    r.rhs(cs(p.C_cf, p.K_cf), &[(1.0, Q(PSI_BF)), (-1.0, Q(PSI_C))]);
    r.rhs(cs(p.C_ca, p.K_ca), &[(1.0, Q(PSI_BA)), (-1.0, Q(PSI_C))]);
    r.rhs(k0(-p.x_df * p.D_f), &draw_f);
    r.rhs(k0(-p.x_da * p.D_a), &draw_a);
    out.push(r);

    let (l, damp) = (p.l, form.fixes(Erratum::Eq92Eq93Damping));
    // (92), fore pitch.
    let jf = p.J_pf + p.m_f * p.x_cf * p.x_cf;
    let mut r = Row::new("92");
    r.lhs([l / 2.0 * k_sf, l / 2.0 * c_sf, jf / l - 1.5 * p.x_cf * p.m_f + l * p.m_f / 2.0], &[(1.0, Q(Z_F))]);
    r.lhs(ms(-(jf / l - p.m_f * p.x_cf / 2.0)), &[(1.0, Q(Z_A))]);
    r.lhs([p.K_a, p.C_a, jf / 2.0 - l * p.x_cf * p.m_f / 4.0], &[(1.0, Q(ALPHA))]);
    let (d_f, s_f) = if damp { (cs(c_df, k_df), cs(c_sf, k_sf)) } else { (k0(k_df), k0(k_sf)) };
    r.lhs(scale(d_f, -l * b / 4.0), &[(1.0, Q(THETA_F))]);
    r.rhs(scale(d_f, -l * b / 4.0), &theta_ff);
    r.rhs(scale(s_f, l / 2.0), &z_wf);
    out.push(r);

    // (93), aft pitch.
    let ja = p.J_pa + p.m_a * p.x_ca * p.x_ca;
    let mut r = Row::new("93");
    r.lhs(ms(ja / l - p.m_a * p.x_ca / 2.0), &[(1.0, Q(Z_F))]);
    let spring_a = if form.fixes(Erratum::Eq93MissingS) { cs(c_sa, k_sa) } else { k0(c_sa + k_sa) };
    r.lhs(scale(spring_a, -l / 2.0), &[(1.0, Q(Z_A))]);
    r.lhs(ms(-(ja / l - 1.5 * p.m_a * p.x_ca + l * p.m_a / 2.0)), &[(1.0, Q(Z_A))]);
    r.lhs([-p.K_a, -p.C_a, -(ja / 2.0 - l * p.x_ca * p.m_a / 4.0)], &[(1.0, Q(ALPHA))]);
    let (d_a, s_a) = if damp { (cs(c_da, k_da), cs(c_sa, k_sa)) } else { (k0(k_da), k0(k_sa)) };
    r.lhs(scale(d_a, l * b / 4.0), &[(1.0, Q(THETA_A))]);
    r.rhs(scale(d_a, l * b / 4.0), &theta_aa);
    r.rhs(scale(s_a, -l / 2.0), &z_wa);
    out.push(r);

    // (95), vertical forces on the whole carbody.
    let mut r = Row::new("95");
    r.lhs([k_sf, c_sf, p.m_f * (1.0 - p.x_cf / l) + p.m_a * p.x_ca / l], &[(1.0, Q(Z_F))]);
    r.lhs([k_sa, c_sa, p.m_a * (1.0 - p.x_ca / l) + p.m_f * p.x_cf / l], &[(1.0, Q(Z_A))]);
    r.lhs(ms(-(p.m_f * p.x_cf + p.m_a * p.x_ca) / 2.0), &[(1.0, Q(ALPHA))]);
    r.lhs(scale(cs(c_df, k_df), -b / 2.0), &[(1.0, Q(THETA_F))]);
    r.lhs(scale(cs(c_da, k_da), -b / 2.0), &[(1.0, Q(THETA_A))]);
    r.rhs(cs(c_sf, k_sf), &z_wf);
    r.rhs(cs(c_sa, k_sa), &z_wa);
    if form.fixes(Erratum::Eq95RollInputs) {
        r.rhs(scale(cs(c_df, k_df), -b / 2.0), &theta_ff);
        r.rhs(scale(cs(c_da, k_da), -b / 2.0), &theta_aa);
    } else {
        r.rhs(scale(cs(c_df, k_df), -1.0), &theta_aa);
        r.rhs(scale(cs(c_df, k_df), -1.0), &theta_ff);
    }
    out.push(r);
    out
}

/// Report row → the Lagrange row (coordinate) it is, for the horizontal plane and roll.
pub const HORIZONTAL: [(&str, usize); 10] = [
    ("96", Y_SF),
    ("97", Y_SA),
    ("98", PSI_SF),
    ("99", PSI_SA),
    ("100", PSI_BF),
    ("101", PSI_BA),
    ("56", THETA_F),
    ("102", THETA_A),
    ("70", Y_C),
    ("72", PSI_C),
];

/// The vertical-plane rows as exact combinations of Lagrange rows (z_f, z_a, α):
/// (92) = (ℓ/2)·L_zf + L_α (moments on the fore section about the centre joint),
/// (93) = −(ℓ/2)·L_za − L_α (aft section, the same), (95) = L_zf + L_za (vertical forces).
pub fn vertical_combination(eq: &str, l: f64) -> [f64; 3] {
    match eq {
        "92" => [l / 2.0, 0.0, 1.0],
        "93" => [0.0, -l / 2.0, -1.0],
        _ => [1.0, 1.0, 0.0],
    }
}
