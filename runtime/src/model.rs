//! A `.eom` model compiled at run time: the same front end as the generator
//! (`model_spec::compile`), its exact matrices evaluated at parameter values, and the
//! same acceptance rules as a generated kernel's `Params::validate` — so a user needs no
//! Rust toolchain to analyse a model, and gets the numbers the kernel would give.

use analysis::{Parametric, System};
use model_spec::{Compiled, MASS_PIVOT_RTOL, Matrix, REQUIRE_RTOL, Report};
use nalgebra::DMatrix;
use std::path::Path;

/// A compiled model and the names the analysis needs, owned once.
#[derive(Debug, Clone)]
pub struct Runtime {
    compiled: Compiled,
    params: Vec<String>,
    units: Vec<String>,
    divisors: Vec<usize>,
}

impl Runtime {
    /// Reads and compiles a model file; the report names file, line and column.
    pub fn load(path: &Path) -> Result<Runtime, Report> {
        model_spec::compile_path(path).map(Runtime::from_compiled)
    }

    /// Compiles model text; `name` is the file name shown in diagnostics.
    pub fn from_text(name: &str, text: &str) -> Result<Runtime, Report> {
        model_spec::compile(name, text).map(Runtime::from_compiled)
    }

    /// A model the front end has compiled already.
    pub fn from_compiled(compiled: Compiled) -> Runtime {
        let params = compiled.model.params.iter().map(|p| p.name.clone()).collect();
        let units = compiled.model.params.iter().map(|p| p.unit.clone()).collect();
        let divisors = compiled.divisors();
        Runtime { compiled, params, units, divisors }
    }

    /// The model's warnings (unused names …), renderable as text.
    pub fn warnings(&self) -> &Report {
        &self.compiled.warnings
    }

    /// The front end's result.
    pub fn compiled(&self) -> &Compiled {
        &self.compiled
    }

    /// Every assembled entry finite, or the generated kernel's message naming the first that is not.
    /// `values`: every symbol's (parameters, then derived parameters).
    fn check_entries(&self, values: &[f64]) -> Result<(), String> {
        let m = &self.compiled.model;
        let sys = &self.compiled.system;
        for (name, mat, inputs) in
            [("M", &sys.m, false), ("C", &sys.c, false), ("K", &sys.k, false), ("B0", &sys.b0, true), ("B1", &sys.b1, true)]
        {
            for ((i, j), p) in mat.nonzero_entries() {
                if !p.eval(values).is_finite() {
                    let col = if inputs { &m.inputs[j].name } else { &m.coords[j].name };
                    return Err(format!("{name}[{}, {col}] is not finite for these values (overflow)", m.coords[i].name));
                }
            }
        }
        Ok(())
    }

    /// M positive definite by the dense LDLᵀ factorisation whose sums the generated
    /// kernel's sparse one reproduces, with the same pivot rule.
    /// `values`: every symbol's (parameters, then derived parameters).
    fn check_mass(&self, values: &[f64]) -> Result<(), String> {
        let n = self.compiled.model.coords.len();
        let m = dense(&self.compiled.system.m, values);
        let mut l = DMatrix::<f64>::zeros(n, n);
        let mut d = vec![0.0; n];
        for k in 0..n {
            for j in 0..k {
                let mut x = m[(k, j)];
                for c in 0..j {
                    x -= l[(k, c)] * l[(j, c)] * d[c];
                }
                l[(k, j)] = x / d[j];
            }
            let diag = m[(k, k)];
            let dk = (0..k).fold(diag, |acc, j| acc - l[(k, j)] * l[(k, j)] * d[j]);
            // Written so that a NaN pivot fails too.
            let positive = dk > MASS_PIVOT_RTOL * diag.abs();
            if !positive {
                let coordinate = &self.compiled.model.coords[k].name;
                return Err(format!(
                    "the mass matrix is not positive definite: its LDLT pivot at `{coordinate}` is {dk}; check the masses and inertias acting on it"
                ));
            }
            d[k] = dk;
        }
        Ok(())
    }
}

/// A matrix of polynomials evaluated densely.
fn dense(a: &Matrix, values: &[f64]) -> DMatrix<f64> {
    DMatrix::from_row_slice(a.rows(), a.cols(), &a.eval(values))
}

impl Parametric for Runtime {
    fn name(&self) -> &str {
        &self.compiled.model.name
    }

    fn param_names(&self) -> &[String] {
        &self.params
    }

    fn param_units(&self) -> &[String] {
        &self.units
    }

    /// The generated `Params::validate`, rule for rule and message for message.
    fn validate(&self, values: &[f64]) -> Result<(), String> {
        if values.len() != self.params.len() {
            return Err(format!("{} takes {} parameter values, got {}", self.name(), self.params.len(), values.len()));
        }
        if let Some((name, v)) = self.params.iter().zip(values).find(|(_, v)| !v.is_finite()) {
            return Err(format!("parameter `{name}` is not finite ({v})"));
        }
        let model = &self.compiled.model;
        let symbols = model.symbol_values(values);
        let np = values.len();
        if let Some((d, v)) = model.derived.iter().zip(&symbols[np..]).find(|(_, v)| !v.is_finite()) {
            return Err(format!("`{}` is {v} for these values: {}", d.name, model_spec::domain::reason(&d.name, *v)));
        }
        if let Some(&i) = self.divisors.iter().find(|&&i| symbols[i] == 0.0) {
            let name = if i < np { self.params[i].clone() } else { model.derived[i - np].name.clone() };
            return Err(format!("parameter `{name}` divides terms of the equations and must not be zero"));
        }
        for r in &model.requires {
            let (lhs, rhs) = (r.lhs.eval(&symbols), r.rhs.eval(&symbols));
            let holds = (lhs - rhs).abs() <= REQUIRE_RTOL * lhs.abs().max(rhs.abs());
            if !holds {
                return Err(format!("relation `{}` does not hold: {lhs} vs {rhs}", r.text));
            }
        }
        for (e, label) in model.frictions().zip(model.friction_labels()) {
            let f = e.coef.eval(&symbols);
            if e.coef.as_constant().is_none() && (f < 0.0 || f.is_nan()) {
                return Err(format!("the friction on `{label}` has magnitude {f}: a Coulomb friction force is never negative"));
            }
        }
        self.check_entries(&symbols)?;
        self.check_mass(&symbols)
    }

    fn assemble_unchecked(&self, values: &[f64]) -> System {
        self.evaluate(&self.compiled.system, values)
    }

    fn derivative_unchecked(&self, values: &[f64], param: usize) -> System {
        match self.compiled.sensitivities.get(param) {
            Some(d) => self.evaluate(d, values),
            None => self.evaluate(&self.compiled.system, &vec![f64::NAN; self.params.len()]),
        }
    }

    fn outputs_unchecked(&self, values: &[f64]) -> analysis::Outputs {
        let m = &self.compiled.model;
        let (ny, n, nu) = (m.outputs.len(), m.coords.len(), m.inputs.len());
        let symbols = m.symbol_values(values);
        let fill = |rows: usize, cols: usize, part: &dyn Fn(&model_spec::OutputDef) -> &Vec<(usize, model_spec::Poly)>| {
            DMatrix::from_fn(rows, cols, |r, c| part(&m.outputs[r]).iter().find(|(j, _)| *j == c).map_or(0.0, |(_, p)| p.eval(&symbols)))
        };
        analysis::Outputs {
            names: m.outputs.iter().map(|o| o.name.clone()).collect(),
            units: m.outputs.iter().map(|o| o.unit.clone()).collect(),
            cq: fill(ny, n, &|o| &o.cq),
            cv: fill(ny, n, &|o| &o.cv),
            ca: fill(ny, n, &|o| &o.ca),
            d: fill(ny, nu, &|o| &o.d),
        }
    }

    fn friction_unchecked(&self, values: &[f64]) -> analysis::Friction {
        let m = &self.compiled.model;
        let symbols = m.symbol_values(values);
        let (n, nu) = (m.coords.len(), m.inputs.len());
        let row = |part: &[(usize, model_spec::Poly)], cols: usize| {
            let mut r = vec![0.0; cols];
            part.iter().for_each(|(i, p)| r[*i] = p.eval(&symbols));
            r
        };
        let es: Vec<&model_spec::Element> = m.frictions().collect();
        let dq: Vec<f64> = es.iter().flat_map(|e| row(&e.delta.coords, n)).collect();
        let du: Vec<f64> = es.iter().flat_map(|e| row(&e.delta.inputs, nu)).collect();
        analysis::Friction {
            labels: m.friction_labels(),
            magnitude: es.iter().map(|e| e.coef.eval(&symbols)).collect(),
            dq: DMatrix::from_row_slice(es.len(), n, &dq),
            du: DMatrix::from_row_slice(es.len(), nu, &du),
        }
    }

    fn declares_load(&self) -> bool {
        self.compiled.model.declares_load
    }

    fn load_unchecked(&self, values: &[f64]) -> Vec<f64> {
        let symbols = self.compiled.model.symbol_values(values);
        self.compiled.model.load.iter().map(|p| p.eval(&symbols)).collect()
    }

    fn mass_params(&self) -> Vec<usize> {
        self.compiled.sensitivities.iter().enumerate().filter(|(_, d)| d.m.nonzeros() > 0).map(|(k, _)| k).collect()
    }

    fn sensitive_params(&self) -> Vec<usize> {
        let nonzero = |d: &model_spec::System| d.matrices().iter().any(|m| m.nonzeros() > 0);
        self.compiled.sensitivities.iter().enumerate().filter(|(_, d)| nonzero(d)).map(|(k, _)| k).collect()
    }
}

impl Runtime {
    /// The matrices of `sys` (the model's, or one of its derivatives) at `values`, with
    /// the model's names.
    fn evaluate(&self, sys: &model_spec::System, values: &[f64]) -> System {
        let model = &self.compiled.model;
        let names = |s: &[model_spec::Symbol]| s.iter().map(|x| x.name.clone()).collect();
        let units = |s: &[model_spec::Symbol]| s.iter().map(|x| x.unit.clone()).collect();
        // A wrong count (a caller's bug) evaluates NaN parameters, which System::check rejects.
        let nan;
        let values = if values.len() == self.params.len() {
            values
        } else {
            nan = vec![f64::NAN; self.params.len()];
            &nan
        };
        let values = &model.symbol_values(values);
        System {
            m: dense(&sys.m, values),
            c: dense(&sys.c, values),
            k: dense(&sys.k, values),
            b0: dense(&sys.b0, values),
            b1: dense(&sys.b1, values),
            coords: names(&model.coords),
            coord_units: units(&model.coords),
            inputs: names(&model.inputs),
            input_units: units(&model.inputs),
        }
    }
}
