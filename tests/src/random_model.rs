//! Random *valid* models as `.eom` text, for differential testing of the whole pipeline.
//!
//! A model is built from a stream of choices ([`Choices`]); an exhausted stream answers
//! 0, the simplest choice, so proptest shrinks a failing model by shrinking its choice
//! vector, and a fuzzer can drive the same generator with raw bytes. Every construct
//! the language has appears: 1–12 coordinates in m or rad, masses (also compensated
//! pairs), springs, dampers, spring–damper pairs, forces from inputs and force laws with
//! `der()`, base-excitation inputs in Δ, sines of angles and second-order potentials
//! (linearised by the generator), components used several times, rigid bodies with points and links between
//! points, `ground` and inputs along axes, negative, rational, decimal and exponent
//! literals, parameter products and powers, monomial divisions, derived parameters
//! (`sqrt`, `sin`, `cos` of parameter expressions, divisions by sums, sines about a
//! parameter angle), `let`s of coefficients
//! and of combinations, `require`s, doc comments that try to escape into code, and
//! names chosen to collide with the kernel's own (`out`, `N`, `Some`, `inv_x`, `k_0` …).
//! Units are consistent by construction: a model the generator writes must compile.

/// A stream of choices; past its end every choice is 0.
#[derive(Debug, Clone)]
pub struct Choices<'a> {
    data: &'a [u32],
    pos: usize,
}

impl<'a> Choices<'a> {
    /// Choices read from `data`.
    pub fn new(data: &'a [u32]) -> Choices<'a> {
        Choices { data, pos: 0 }
    }

    /// A number in `0..n` (0 when `n` ≤ 1 or the stream is exhausted).
    pub fn below(&mut self, n: usize) -> usize {
        let v = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        if n <= 1 { 0 } else { v as usize % n }
    }

    /// True with probability about `percent`/100 (false once exhausted).
    pub fn chance(&mut self, percent: usize) -> bool {
        let v = self.data.get(self.pos).copied();
        self.pos += 1;
        v.is_some_and(|v| (v as usize % 100) < percent)
    }

    /// One of the items.
    pub fn pick<'s, T>(&mut self, items: &'s [T]) -> &'s T {
        &items[self.below(items.len())]
    }
}

/// Names that collide with the kernel's own items, locals, temporaries, prelude and
/// derive names, or with each other once mangled (`x^-2` vs `inv_x^2`).
pub const ADVERSARIAL_NAMES: &[&str] = &[
    "x",
    "x_2",
    "inv_x",
    "inv_x_2",
    "x_pow2",
    "inv_x_pow2",
    "k_0",
    "k_0_1",
    "m_x_x",
    "k_x_y",
    "out",
    "p",
    "N",
    "NU",
    "NP",
    "MODEL",
    "COORDS",
    "INPUTS",
    "PARAMS",
    "PARAM_UNITS",
    "PARAM_DOCS",
    "ASSEMBLE_OPS",
    "REQUIRE_RTOL",
    "MASS_PIVOT_RTOL",
    "Kernel",
    "Params",
    "Matrices",
    "ParamError",
    "None",
    "Some",
    "Ok",
    "Err",
    "Option",
    "Result",
    "Default",
    "Debug",
    "Clone",
    "Copy",
    "f64",
    "usize",
    "str",
    "core",
    "std",
    "assemble",
    "validate",
    "to_array",
    "from_slice",
    "get",
    "set",
    "zeros",
    "lhs",
    "rhs",
    "a",
    "d",
    "s",
    "i",
    "j",
    "k",
    "m",
    "c",
    "b0",
    "b1",
    "x_",
    "prod",
    "t0",
    "name",
    "value",
    "matrix",
    "row",
    "col",
    "coordinate",
    "pivot",
    "scale",
    "close",
    "v",
    "f",
    "e",
    "E",
    "l",
    "V",
    "F",
    "u",
    "q",
    "M",
    "C",
    "K",
    "B0",
    "B1",
    "alpha",
    "psi_c",
    "theta",
    "phi_1",
    "main",
    "vec",
    "Vec",
    "String",
    "Box",
    "drop",
    "panic",
    "write",
    "u8",
    "i32",
    "bool",
    "char",
    "self_",
    "NotFinite",
    "Violated",
    "fmt",
    "is_finite",
    "mul",
    "neg",
];

/// Doc comment lines that try to end their comment and become code.
const HOSTILE_DOCS: &[&str] = &[
    "/// plain words",
    "/// */ pub fn injected() {}",
    "/// \"quoted\" and {braces} and `ticks`",
    "#[doc = \"x\\npub fn injected() {}\"]",
    "#[doc = \"carriage\\rreturn\"]",
    "/** block\n    pub fn injected() {} */",
    "/// unicode ↔ ψ̇ — ½·k·Δ²",
    "#[doc = \"bidi \\u{202e} override\"]",
];

/// The physical kind of a parameter, which fixes its unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Mass,
    Inertia,
    Stiff,
    RotStiff,
    Damp,
    RotDamp,
    Length,
    Ratio,
    Speed,
    Force,
}

impl Kind {
    fn unit(self) -> &'static str {
        match self {
            Kind::Mass => "kg",
            Kind::Inertia => "kg*m^2",
            Kind::Stiff => "N/m",
            Kind::RotStiff => "N*m/rad",
            Kind::Damp => "N*s/m",
            Kind::RotDamp => "N*m*s/rad",
            Kind::Length => "m",
            Kind::Ratio => "1",
            Kind::Speed => "m/s",
            Kind::Force => "N",
        }
    }
}

/// Units of coordinates and inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Dim {
    /// m
    Length,
    /// rad
    Angle,
    /// N
    Force,
    /// N*m
    Moment,
}

impl Dim {
    fn unit(self) -> &'static str {
        match self {
            Dim::Length => "m",
            Dim::Angle => "rad",
            Dim::Force => "N",
            Dim::Moment => "N*m",
        }
    }
}

struct Gen<'c, 'd> {
    ch: &'c mut Choices<'d>,
    used: Vec<String>,
    params: Vec<(String, Kind)>,
    coords: Vec<(String, Dim)>,
    inputs: Vec<(String, Dim)>,
    /// Statements other than declarations, in order.
    body: Vec<String>,
    serial: usize,
}

/// One random valid model as `.eom` text.
pub fn random_model(ch: &mut Choices<'_>) -> String {
    let mut g = Gen { ch, used: Vec::new(), params: Vec::new(), coords: Vec::new(), inputs: Vec::new(), body: Vec::new(), serial: 0 };
    let model_name = g.fresh("model");
    let n = 1 + g.ch.below(12);
    for _ in 0..n {
        let d = if g.ch.chance(35) { Dim::Angle } else { Dim::Length };
        let name = g.fresh("q");
        g.coords.push((name, d));
    }
    // Every coordinate gets a direct positive mass, so M is positive definite for
    // positive parameters; further elements act on random combinations.
    for i in 0..n {
        g.direct_mass(i);
    }
    let extra = g.ch.below(10);
    for _ in 0..extra {
        g.element();
    }
    if g.ch.chance(25) {
        g.require();
    }
    if g.ch.chance(35) {
        g.bodies();
    }
    if g.ch.chance(25) {
        g.component();
    }
    for _ in 0..g.ch.below(3) {
        g.output();
    }
    // Drawn last, so that the models of earlier seeds are those they were before friction.
    if g.ch.chance(30) {
        for _ in 0..1 + g.ch.below(3) {
            g.friction();
        }
    }
    g.render(&model_name)
}

impl Gen<'_, '_> {
    fn fresh(&mut self, prefix: &str) -> String {
        if self.ch.chance(60) {
            for _ in 0..4 {
                let cand = *self.ch.pick(ADVERSARIAL_NAMES);
                if !self.used.iter().any(|u| u == cand) {
                    self.used.push(cand.to_string());
                    return cand.to_string();
                }
            }
        }
        loop {
            self.serial += 1;
            let cand = format!("{prefix}{}", self.serial);
            if !self.used.contains(&cand) {
                self.used.push(cand.clone());
                return cand;
            }
        }
    }

    /// A parameter of this kind: an existing one or a new one.
    fn param(&mut self, kind: Kind) -> String {
        let existing: Vec<String> = self.params.iter().filter(|(_, k)| *k == kind).map(|(n, _)| n.clone()).collect();
        if !existing.is_empty() && self.ch.chance(50) {
            return self.ch.pick(&existing).clone();
        }
        let prefix = match kind {
            Kind::Mass | Kind::Inertia => "m",
            Kind::Stiff | Kind::RotStiff => "k",
            Kind::Damp | Kind::RotDamp => "c",
            Kind::Length => "l",
            Kind::Ratio => "r",
            Kind::Speed => "V",
            Kind::Force => "f",
        };
        let name = self.fresh(prefix);
        self.params.push((name.clone(), kind));
        name
    }

    /// An input of this unit: an existing one or a new one.
    fn input(&mut self, d: Dim) -> String {
        let existing: Vec<String> = self.inputs.iter().filter(|(_, k)| *k == d).map(|(n, _)| n.clone()).collect();
        if !existing.is_empty() && self.ch.chance(50) {
            return self.ch.pick(&existing).clone();
        }
        let name = self.fresh("u");
        self.inputs.push((name.clone(), d));
        name
    }

    fn number(&mut self, positive: bool) -> String {
        let n = match self.ch.below(7) {
            0 => format!("{}", 1 + self.ch.below(5)),
            1 => format!("{}/{}", 1 + self.ch.below(9), 2 + self.ch.below(7)),
            2 => "0.25".to_string(),
            3 => "1e-3".to_string(),
            4 => "2.5e2".to_string(),
            5 => "1.5".to_string(),
            _ => "3".to_string(),
        };
        if !positive && self.ch.chance(30) { format!("-{n}") } else { n }
    }

    /// A dimensionless parameter expression (positive for positive parameters if asked).
    fn dimless(&mut self, positive: bool) -> String {
        match self.ch.below(12) {
            0 | 1 => self.number(positive),
            2 => self.param(Kind::Ratio),
            3 => format!("{}/{}", self.param(Kind::Ratio), self.param(Kind::Ratio)),
            4 => format!("({} + 2*{})", self.param(Kind::Ratio), self.param(Kind::Ratio)),
            5 => format!("{}^{}", self.param(Kind::Ratio), *self.ch.pick(&["2", "-1", "3", "-2"])),
            6 => format!("{}/{}", self.param(Kind::Length), self.param(Kind::Length)),
            // Derived parameters: positive for positive parameters.
            8 => format!("sqrt({}*{})", self.param(Kind::Ratio), self.param(Kind::Ratio)),
            9 => format!("{}/({} + {}^2)", self.param(Kind::Ratio), self.param(Kind::Ratio), self.param(Kind::Ratio)),
            10 => format!("(1 + cos({})^2)", self.dimless(false)),
            11 if !positive => format!("{}({})", *self.ch.pick(&["sin", "cos"]), self.dimless(false)),
            _ => format!("{}*{}", self.number(positive), self.param(Kind::Ratio)),
        }
    }

    fn length(&mut self) -> String {
        let l = self.param(Kind::Length);
        match self.ch.below(9) {
            0 => l,
            7 => format!("sqrt({l}*{})", self.param(Kind::Length)),
            8 => format!("{l}/(1 + {})", self.param(Kind::Ratio)),
            1 => format!("2*{l}"),
            2 => format!("{l}*{}", self.param(Kind::Ratio)),
            3 => format!("({l} + {})/2", self.param(Kind::Length)),
            4 => format!("{l}^2/{}", self.param(Kind::Length)),
            5 => format!("-{l}"),
            _ => format!("{l}/3"),
        }
    }

    fn inv_length(&mut self) -> String {
        let l = self.param(Kind::Length);
        match self.ch.below(5) {
            0 => format!("1/{l}"),
            1 => format!("{}/{l}", self.param(Kind::Ratio)),
            2 => format!("2/(3*{l})"),
            3 => format!("{}/{l}^2", self.param(Kind::Length)),
            _ => format!("-1/(2*{l})"),
        }
    }

    /// Coefficient turning a variable of unit `var` into a term of unit `target`.
    fn coef(&mut self, target: Dim, var: Dim) -> String {
        match (target, var) {
            (Dim::Length, Dim::Angle) => self.length(),
            (Dim::Angle, Dim::Length) => self.inv_length(),
            _ => self.dimless(false),
        }
    }

    fn term(&mut self, target: Dim, var: &str, var_dim: Dim) -> String {
        // sin θ ≈ θ to first order: the generator linearises it back.
        let wrapped;
        let var = if var_dim == Dim::Angle && self.ch.chance(15) {
            wrapped = if self.ch.chance(40) {
                // About an angle that is a parameter: sin(a + θ) − sin(a) ≈ cos(a)·θ.
                let a = self.dimless(false);
                format!("(sin({a} + {var}) - sin({a}))")
            } else {
                format!("sin({var})")
            };
            wrapped.as_str()
        } else {
            var
        };
        let form = self.ch.below(5);
        if form == 0 && target == var_dim {
            return var.to_string();
        }
        let c = self.coef(target, var_dim);
        match form {
            0 | 1 => format!("{c}*{var}"),
            2 => format!("{var}*{c}"),
            3 => format!("({c})*{var}"),
            _ => format!("{c}*{var}/3"),
        }
    }

    /// A combination Δ of unit `target` over 1–3 distinct coordinates and, if allowed,
    /// an input; possibly through a `let`.
    fn delta(&mut self, target: Dim, inputs: bool) -> String {
        let n = self.coords.len();
        let k = 1 + self.ch.below(n.min(3));
        let mut picked: Vec<usize> = Vec::new();
        while picked.len() < k {
            let i = self.ch.below(n);
            if picked.contains(&i) {
                // A repeated choice (or an exhausted stream) takes the next free coordinate.
                let next = (0..n).map(|d| (i + d) % n).find(|c| !picked.contains(c)).unwrap_or(i);
                picked.push(next);
            } else {
                picked.push(i);
            }
        }
        let mut terms: Vec<String> = picked
            .iter()
            .map(|&i| {
                let (name, d) = self.coords[i].clone();
                self.term(target, &name, d)
            })
            .collect();
        if inputs && self.ch.chance(30) {
            let d = if self.ch.chance(70) { Dim::Length } else { Dim::Angle };
            let u = self.input(d);
            terms.push(self.term(target, &u, d));
        }
        let mut text = terms[0].clone();
        for t in &terms[1..] {
            text = format!("{text} {} {t}", if self.ch.chance(50) { "+" } else { "-" });
        }
        if terms.len() > 1 && self.ch.chance(20) {
            text = format!("-({text})");
        }
        if self.ch.chance(20) {
            let name = self.fresh("d");
            self.body.push(format!("let {name} = {text};"));
            return name;
        }
        text
    }

    fn mass_coef(&mut self, d: Dim) -> String {
        let text = match d {
            Dim::Length => {
                let m = self.param(Kind::Mass);
                match self.ch.below(5) {
                    0 | 1 => m,
                    2 => format!("{m}*{}", self.dimless(true)),
                    3 if self.ch.chance(40) => {
                        let other = self.param(Kind::Mass);
                        if other == m { format!("{m}/2") } else { format!("{m}*{other}/({m} + {other})") }
                    }
                    3 => format!("({m} + {})", self.param(Kind::Mass)),
                    _ => format!("{m}*{}/{}", self.param(Kind::Length), self.param(Kind::Length)),
                }
            }
            _ => match self.ch.below(5) {
                0 | 1 => self.param(Kind::Inertia),
                2 => format!("{}*{}^2", self.param(Kind::Mass), self.param(Kind::Length)),
                3 => format!("{}*{}*{}", self.param(Kind::Mass), self.param(Kind::Length), self.param(Kind::Length)),
                _ => format!("{} + {}*{}^2/12", self.param(Kind::Inertia), self.param(Kind::Mass), self.param(Kind::Length)),
            },
        };
        if self.ch.chance(15) {
            let name = self.fresh("mc");
            self.body.push(format!("let {name} = {text};"));
            return name;
        }
        text
    }

    fn doc(&mut self) {
        if self.ch.chance(15) {
            let d = *self.ch.pick(HOSTILE_DOCS);
            self.body.push(d.to_string());
        }
    }

    fn direct_mass(&mut self, i: usize) {
        let (name, d) = self.coords[i].clone();
        let c = self.mass_coef(d);
        self.doc();
        if self.ch.chance(10) {
            // A compensated pair: (c + m′) on q, then −m′ on q; the total is c.
            let extra = self.param(if d == Dim::Length { Kind::Mass } else { Kind::Inertia });
            self.body.push(format!("mass {c} + {extra} on {name};"));
            self.body.push(format!("mass -{extra} on {name};"));
        } else {
            self.body.push(format!("mass {c} on {name};"));
        }
    }

    fn unit_of_delta(&mut self) -> Dim {
        if self.ch.chance(35) { Dim::Angle } else { Dim::Length }
    }

    fn spring_coef(&mut self, d: Dim) -> String {
        match d {
            Dim::Length => {
                let k = self.param(Kind::Stiff);
                match self.ch.below(4) {
                    0 | 1 => k,
                    2 => format!("{}*{k}", self.dimless(false)),
                    _ => format!("{k}*{}/{}", self.param(Kind::Length), self.param(Kind::Length)),
                }
            }
            _ => match self.ch.below(4) {
                0 | 1 => self.param(Kind::RotStiff),
                2 => format!("{}*{}^2", self.param(Kind::Stiff), self.param(Kind::Length)),
                _ => format!("-{}*{}", self.param(Kind::RotStiff), self.param(Kind::Ratio)),
            },
        }
    }

    fn damper_coef(&mut self, d: Dim) -> String {
        match d {
            Dim::Length => {
                let c = self.param(Kind::Damp);
                if self.ch.chance(50) { c } else { format!("{c}*{}", self.dimless(true)) }
            }
            _ => {
                if self.ch.chance(50) {
                    self.param(Kind::RotDamp)
                } else {
                    format!("{}*{}^2", self.param(Kind::Damp), self.param(Kind::Length))
                }
            }
        }
    }

    /// Coefficient of a force-law term: force (or moment) per unit of the variable, or
    /// per unit rate when `rate`.
    fn law_coef(&mut self, force: Dim, var: Dim, rate: bool) -> String {
        let moment = force == Dim::Moment;
        match (moment, var, rate) {
            (false, Dim::Length, false) => self.spring_coef(Dim::Length),
            (false, Dim::Length, true) => match self.ch.below(3) {
                0 => self.param(Kind::Damp),
                1 => format!("{}/{}", self.param(Kind::Force), self.param(Kind::Speed)),
                _ => format!("-2*{}/{}", self.param(Kind::Force), self.param(Kind::Speed)),
            },
            (false, _, false) | (true, Dim::Length, false) => {
                if self.ch.chance(50) {
                    self.param(Kind::Force)
                } else {
                    format!("{}*{}", self.param(Kind::Stiff), self.param(Kind::Length))
                }
            }
            (false, _, true) | (true, Dim::Length, true) => {
                if self.ch.chance(50) {
                    format!("{}*{}/{}", self.param(Kind::Force), self.param(Kind::Length), self.param(Kind::Speed))
                } else {
                    format!("{}*{}", self.param(Kind::Damp), self.param(Kind::Length))
                }
            }
            (true, _, false) => self.spring_coef(Dim::Angle),
            (true, _, true) => self.damper_coef(Dim::Angle),
        }
    }

    /// A force along Δ: from inputs, or a force law in coordinates, rates and inputs.
    fn force(&mut self) {
        let d = self.unit_of_delta();
        let f = if d == Dim::Length { Dim::Force } else { Dim::Moment };
        let along = self.delta(d, false);
        // Terms of distinct kinds, so that no two can cancel: an input of the force's own
        // unit, another input, the rate of a combination, a coordinate (its rate only if
        // no combination rate is there).
        let mut kinds = vec![0, 1, 2, 3];
        let mut chosen = Vec::new();
        for _ in 0..1 + self.ch.below(3) {
            chosen.push(kinds.remove(self.ch.below(kinds.len())));
        }
        let mut terms = Vec::new();
        for &kind in &chosen {
            let t = match kind {
                0 => {
                    let u = self.input(f);
                    if self.ch.chance(50) { u } else { format!("{}*{u}", self.dimless(false)) }
                }
                1 => {
                    // A force input scaled into a moment, or a displacement input through a stiffness.
                    if f == Dim::Moment {
                        let u = self.input(Dim::Force);
                        format!("{}*{u}", self.length())
                    } else {
                        let u = self.input(Dim::Length);
                        let rate = self.ch.chance(30);
                        let c = self.law_coef(f, Dim::Length, rate);
                        if rate { format!("{c}*der({u})") } else { format!("{c}*{u}") }
                    }
                }
                2 => {
                    let d2 = self.unit_of_delta();
                    let c = self.law_coef(f, d2, true);
                    let inner = self.delta(d2, false);
                    format!("{c}*der({inner})")
                }
                _ => {
                    let i = self.ch.below(self.coords.len());
                    let (q, qd) = self.coords[i].clone();
                    let rate = !chosen.contains(&2) && self.ch.chance(40);
                    let c = self.law_coef(f, qd, rate);
                    if rate { format!("{c}*der({q})") } else { format!("({c})*{q}") }
                }
            };
            terms.push(t);
        }
        let mut text = terms[0].clone();
        for t in &terms[1..] {
            text = format!("{text} {} {t}", if self.ch.chance(50) { "+" } else { "-" });
        }
        self.body.push(format!("force {text} along {along};"));
    }

    fn element(&mut self) {
        self.doc();
        match self.ch.below(8) {
            0 => {
                let d = self.unit_of_delta();
                let on = self.delta(d, false);
                let c = self.mass_coef(d);
                self.body.push(format!("mass {c} on {on};"));
            }
            1 | 2 => {
                let d = self.unit_of_delta();
                let on = self.delta(d, true);
                let k = self.spring_coef(d);
                self.body.push(format!("spring {k} on {on};"));
            }
            3 => {
                let d = self.unit_of_delta();
                let on = self.delta(d, true);
                let c = self.damper_coef(d);
                self.body.push(format!("damper {c} on {on};"));
            }
            4 => {
                let d = self.unit_of_delta();
                let on = self.delta(d, true);
                let (k, c) = (self.spring_coef(d), self.damper_coef(d));
                self.body.push(format!("spring {k}, damper {c} on {on};"));
            }
            5 => self.force(),
            6 => self.potential(),
            _ => self.load(),
        }
    }

    /// Coulomb friction on a random combination (inputs allowed): a force for a length, a
    /// moment for an angle, as a parameter or its product with a ratio or a positive number.
    fn friction(&mut self) {
        self.doc();
        let d = self.unit_of_delta();
        let on = self.delta(d, true);
        let force = match self.ch.below(3) {
            0 => self.param(Kind::Force),
            1 => format!("{}*{}", self.param(Kind::Ratio), self.param(Kind::Force)),
            _ => format!("{}*{}", self.number(true), self.param(Kind::Force)),
        };
        let magnitude = match d {
            Dim::Angle => format!("{force}*{}", self.param(Kind::Length)),
            _ => force,
        };
        self.body.push(format!("friction {magnitude} on {on};"));
    }

    /// A steady load: a potential with a first-order part (`load F·x`, a pendulum's
    /// `F·l·(1 − cos θ) + k·θ`) or a constant force along Δ.
    fn load(&mut self) {
        let (q, d) = self.coords[self.ch.below(self.coords.len())].clone();
        let text = match (d, self.ch.chance(50)) {
            (Dim::Length, true) => format!("load {}*{q};", self.param(Kind::Force)),
            (Dim::Angle, true) => format!(
                "load {}*{}*(1 - cos({q})) + {}*{q};",
                self.param(Kind::Force),
                self.param(Kind::Length),
                self.param(Kind::RotStiff)
            ),
            _ => {
                let along = self.delta(d, false);
                let f = if d == Dim::Length {
                    self.param(Kind::Force)
                } else {
                    format!("{}*{}", self.param(Kind::Force), self.param(Kind::Length))
                };
                format!("load {f} along {along};")
            }
        };
        self.body.push(text);
    }

    /// A potential of second order in the coordinates, so q = 0 is an equilibrium:
    /// a torsion-like `k·(1 − cos θ)`, a cross term `k·x·y`, or a gravity term
    /// `−m·g·l·cos θ` (its constant is dropped).
    fn potential(&mut self) {
        let (q, d) = self.coords[self.ch.below(self.coords.len())].clone();
        let (r, e) = self.coords[self.ch.below(self.coords.len())].clone();
        let text = match (d, e, self.ch.below(3)) {
            (Dim::Angle, _, 0) => format!("{}*(1 - cos({q}))", self.param(Kind::RotStiff)),
            (Dim::Angle, _, 1) => format!("-{}*{}*cos({q})", self.param(Kind::Force), self.param(Kind::Length)),
            (Dim::Length, Dim::Length, _) => format!("{}*{q}*{r}/2", self.spring_coef(Dim::Length)),
            (Dim::Angle, Dim::Angle, _) => format!("{}*{q}*{r}", self.param(Kind::RotStiff)),
            (Dim::Length, Dim::Angle, _) | (Dim::Angle, Dim::Length, _) => format!("{}*{q}*{r}", self.param(Kind::Force)),
            _ => format!("{}*{q}^2", self.spring_coef(d)),
        };
        self.body.push(format!("potential {text};"));
    }

    /// One or two rigid bodies, each with 1–4 free motions (at least one translation, so
    /// every link deflects), points at random offsets, and links from its points to
    /// `ground`, an input or another body's point along an axis its free translation moves.
    fn bodies(&mut self) {
        const MOTIONS: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];
        let mut points: Vec<(String, usize, Vec<usize>)> = Vec::new(); // (point, body, free translations)
        for b in 0..1 + self.ch.below(2) {
            let name = self.fresh("body");
            let t = self.ch.below(3);
            let mut free = vec![t];
            for _ in 0..self.ch.below(4) {
                let m = self.ch.below(6);
                if !free.contains(&m) {
                    free.push(m);
                }
            }
            let mass = self.mass_coef(Dim::Length);
            let inertia: Vec<String> = (0..3).map(|_| self.mass_coef(Dim::Angle)).collect();
            // A massless frame moves only by combinations of the model's coordinates.
            let frame = self.ch.chance(20);
            let motions: Vec<String> = free.iter().map(|&m| format!("{} = {}", MOTIONS[m], self.fresh("q"))).collect();
            // Further motions given by combinations of coordinates declared so far (`moves`).
            let mut moved: Vec<usize> = Vec::new();
            let mut moves: Vec<String> = Vec::new();
            if frame || self.ch.chance(35) {
                for (m, motion) in MOTIONS.iter().enumerate() {
                    if (frame || !free.contains(&m)) && self.ch.chance(40) {
                        let d = if m < 3 { Dim::Length } else { Dim::Angle };
                        let e = self.delta(d, false);
                        moves.push(format!("{motion} = {e}"));
                        moved.push(m);
                    }
                }
            }
            if frame && moved.iter().all(|&m| m >= 3) {
                moves.push(format!("z = {}", self.delta(Dim::Length, false)));
                moved.push(2);
            }
            self.doc();
            let moves = if moves.is_empty() { String::new() } else { format!(", moves ({})", moves.join(", ")) };
            if frame {
                self.body.push(format!("body {name}: {};", &moves[2..]));
            } else {
                self.body.push(format!(
                    "body {name}: mass {mass}, inertia ({}), free ({}){moves};",
                    inertia.join(", "),
                    motions.join(", ")
                ));
            }
            let own: &[usize] = if frame { &[] } else { &free };
            let translations: Vec<usize> = own.iter().chain(&moved).copied().filter(|&m| m < 3).collect();
            for _ in 0..1 + self.ch.below(2) {
                let p = self.fresh("p");
                let at: Vec<String> = (0..3).map(|_| if self.ch.chance(30) { "0".to_string() } else { self.length() }).collect();
                self.body.push(format!("point {p} on {name} at ({});", at.join(", ")));
                points.push((p, b, translations.clone()));
            }
        }
        for k in 0..points.len() {
            let (a, body, translations) = points[k].clone();
            let others: Vec<String> = points.iter().filter(|p| p.1 != body).map(|p| p.0.clone()).collect();
            let other = match self.ch.below(3) {
                0 if !others.is_empty() => self.ch.pick(&others).clone(),
                1 if self.ch.chance(30) => format!("({} + {})/2", self.input(Dim::Length), self.input(Dim::Length)),
                1 => self.input(Dim::Length),
                _ => "ground".to_string(),
            };
            let t = *self.ch.pick(&translations);
            let axis = match (t, self.ch.chance(25)) {
                (0, true) => "(0.6, 0, 0.8)".to_string(),
                (2, true) => "(0, -0.8, 0.6)".to_string(),
                _ => ["x", "y", "z"][t].to_string(),
            };
            let (sk, dc) = (self.spring_coef(Dim::Length), self.damper_coef(Dim::Length));
            let coefs = match self.ch.below(3) {
                0 => format!("spring {sk}"),
                1 => format!("damper {dc}"),
                _ => format!("spring {sk}, damper {dc}"),
            };
            let (a, other) = if self.ch.chance(30) && other != "ground" && !other.starts_with('(') { (other, a) } else { (a, other) };
            self.body.push(format!("{coefs} between {a} and {other} along {axis};"));
        }
    }

    /// A component of one mass on a spring to an existing coordinate, its names spliced
    /// with the instance's argument, used one to three times.
    fn component(&mut self) {
        self.serial += 1;
        let n = self.serial;
        let (q, d) = self.coords[self.ch.below(self.coords.len())].clone();
        let to = self.term(Dim::Length, &q, d);
        let k = self.spring_coef(Dim::Length);
        let c = self.damper_coef(Dim::Length);
        self.body.push(format!(
            "component part{n}(s) {{ param mp{n}$s: kg; coord qp{n}$s: m; mass mp{n}$s on qp{n}$s; spring {k}, damper {c} on qp{n}$s - {to}; }}"
        ));
        for i in 0..1 + self.ch.below(3) {
            let arg = *self.ch.pick(&["a", "b", "_f"]);
            self.body.push(format!("use part{n}({arg}{i});"));
        }
    }

    /// An output: a combination of coordinates, perhaps a rate and an input, in metres.
    fn output(&mut self) {
        let name = self.fresh("y");
        let mut text = self.delta(Dim::Length, true);
        if self.ch.chance(40) {
            let (q, d) = self.coords[self.ch.below(self.coords.len())].clone();
            let l = if d == Dim::Angle { self.length() } else { self.dimless(false) };
            text = format!("{text} + ({l})*der({q})*{}", self.param(Kind::Length));
            // der(q)·length has unit m/s·… : keep the unit m by a time-like factor.
            text = text.replace(&format!("*der({q})*"), &format!("*der({q})/{}*", self.param(Kind::Speed)));
        }
        self.body.push(format!("output {name} = {text};"));
        if self.ch.chance(30) {
            // An acceleration (of a combination without inputs, whose rates have no rate).
            let name = self.fresh("acc");
            let text = self.delta(Dim::Length, false);
            self.body.push(format!("output {name} = der(der({text}));"));
        }
    }

    fn require(&mut self) {
        let text = if self.ch.chance(50) {
            let (a, b) = (self.param(Kind::Length), self.param(Kind::Length));
            let c = self.fresh("l");
            self.params.push((c.clone(), Kind::Length));
            format!("require {a} + 2*{b} == {c};")
        } else {
            let (m, l) = (self.param(Kind::Mass), self.param(Kind::Length));
            let c = self.fresh("m");
            self.params.push((c.clone(), Kind::Mass));
            format!("require {m}*{l} == {c}*{l}/2;")
        };
        self.body.push(text);
    }

    /// Declarations interleaved with the body at random places (a declaration may follow
    /// its uses; a `let` may not, and the body keeps its order).
    fn render(self, name: &str) -> String {
        let mut decls: Vec<String> = Vec::new();
        for (n, k) in &self.params {
            decls.push(format!("param {n}: {};", k.unit()));
        }
        for (n, d) in &self.coords {
            decls.push(format!("coord {n}: {};", d.unit()));
        }
        for (n, d) in &self.inputs {
            decls.push(format!("input {n}: {};", d.unit()));
        }
        let mut lines: Vec<String> = self.body;
        for d in decls {
            let at = self.ch.below(lines.len() + 1);
            // A doc line documents the statement after it: never separate them.
            let at = (at..=lines.len()).find(|&i| i == 0 || !is_doc(&lines[i - 1])).unwrap_or(lines.len());
            lines.insert(at, d);
        }
        let mut s = format!("/// Random model.\nmodel {name} {{\n");
        for l in lines {
            s.push_str("    ");
            s.push_str(&l);
            s.push('\n');
        }
        s.push_str("}\n");
        s
    }
}

fn is_doc(line: &str) -> bool {
    line.starts_with("///") || line.starts_with("#[doc") || line.starts_with("/**")
}

/// proptest strategy of choice vectors for [`random_model`].
pub fn choices() -> impl proptest::strategy::Strategy<Value = Vec<u32>> {
    proptest::collection::vec(proptest::prelude::any::<u32>(), 0..400)
}

/// The model for a seed (the compile test's fixed models): choices from splitmix64.
pub fn seeded_model(seed: u64) -> String {
    let mut x = seed;
    let data: Vec<u32> = (0..400)
        .map(|_| {
            x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            (z ^ (z >> 31)) as u32
        })
        .collect();
    random_model(&mut Choices::new(&data))
}

/// The reproductions from the issue that built this suite, run by the differential and
/// compile tests as regression tests.
pub const REPRODUCTIONS: &[&str] = &[
    // A negated group lost its sign: -(k1 + k2)... came out as -k1 + k2.
    "model sign { param m: kg; param k1: N/m; param k2: N/m; param a: N/m; param b: N/m; coord x: m; coord y: m;
       mass m on x; mass m on y; spring k1 on x - y; spring k2 on x + y; force -a*x - b*x along x; force a*x + b*x along y; }",
    // Temporaries collided: x^-2 and inv_x^2 both bound __inv_x_2; also x_2 and k_0 against entry temporaries.
    "model collide { param m: kg; param x: 1; param inv_x: 1; param m2: kg; param x_2: 1; param k_0: N/m; param k: N/m;
       coord q1: m; coord q2: m; coord q3: m;
       mass m*x^-2 on q1; mass m*inv_x^2 on q2; mass m2*x^-2 + m*x_2^2 on q3;
       spring k_0^2/k on q1 - q3; spring k*x_2 on q1 - q2; spring k*x on q2 - q3; }",
    // Names that broke compilation as locals, items or prelude names.
    "model N { param out: kg; param N: kg; param NU: N/m; param NP: N/m; param MODEL: kg; param COORDS: N/m; param PARAMS: 1;
       param ASSEMBLE_OPS: 1; param REQUIRE_RTOL: 1; param Kernel: N*s/m; param None: kg; param Some: N/m; param Ok: 1; param Err: 1;
       coord p: m; coord Matrices: m; input assemble: m;
       mass out + N*Ok on p; mass MODEL + None*Err on Matrices; spring NU*PARAMS on p - assemble; spring NP + Some on p - Matrices;
       damper Kernel*ASSEMBLE_OPS/REQUIRE_RTOL on Matrices; spring COORDS on Matrices; }",
    // Index constants named like types, crates and the kernel's own items.
    "model idx { param m: kg; param k: N/m; param assemble_values: kg; param Values: N/m;
       coord usize: m; coord core: m; coord NNZ_M: m; coord M_PATTERN: m; input Values_: m; input N: m;
       mass m on usize; mass m on core; mass assemble_values on NNZ_M; mass m on M_PATTERN; spring Values on usize - Values_;
       spring k on M_PATTERN - N; spring k on core - NNZ_M; }",
    // Doc text that tried to become code.
    "#![doc = \"x\\npub fn g() {}\"]\n/** a block doc\n pub fn f() {} */\nmodel docs { /// */ pub fn h() {}\n param m: kg; coord x: m; mass m on x; }",
];

/// A chain of `n` masses, the kind of model the sparse layout is for: a mass on every
/// coordinate and a coupling mass on every third link (so M has off-diagonal entries and
/// its factorisation fill), springs and dampers on every link, a base input and a force.
pub fn chain_model(n: usize) -> String {
    let mut s = format!("model chain{n} {{\n    param m: kg; param mc: kg; param k: N/m; param c: N*s/m; input u: m; input F: N;\n");
    for i in 1..=n {
        s.push_str(&format!("    coord x{i}: m; mass m*{} on x{i};\n", 1 + i % 5));
    }
    s.push_str("    spring k, damper c on x1 - u;\n    force F along x1;\n");
    for i in 1..n {
        s.push_str(&format!("    spring {}*k, damper c on x{} - x{i};\n", 1 + i % 3, i + 1));
        if i % 3 == 0 {
            s.push_str(&format!("    mass mc on x{} - x{i};\n", i + 1));
        }
    }
    s.push_str("}\n");
    s
}

#[cfg(test)]
mod friction_coverage {
    #[test]
    /// The default differential and compile runs (24 seeds) meet friction elements.
    fn the_default_seeds_draw_friction_elements() {
        let models: Vec<String> = (0..24).map(super::seeded_model).collect();
        let frictions: Vec<&str> = models.iter().flat_map(|m| m.lines()).filter(|l| l.trim_start().starts_with("friction ")).collect();
        assert!(frictions.len() >= 5, "{frictions:?}");
    }
}
