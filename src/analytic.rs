//! Analytic test functions run as scenarios: the campaign machinery, the samplers and the
//! analyses (sensitivity indices, rare-event estimators) are verified on functions whose answers
//! are known in closed form, through the very code path the physics takes.
//!
//! A scenario with an `[analytic]` table evaluates its function instead of the drop; the value is
//! the summary field `analytic_y`. The inputs are `analytic.x.0`, `analytic.x.1`, ..., so a
//! campaign disperses them with ordinary dotted paths.

use crate::error::InputError;
use crate::outcome::RunStatus;
use crate::scenario::{Analytic, AnalyticFunction};
use crate::summary::Summary;

/// Most inputs an analytic function takes (a bound on the campaign's dimension, not a model rule).
pub const MAX_INPUTS: usize = 64;

/// A validated analytic function with its parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct AnalyticModel {
    pub function: AnalyticFunction,
    pub x: Vec<f64>,
    /// Ishigami's a and b.
    pub a: f64,
    pub b: f64,
    /// G-function's a_i; the linear model's coefficients.
    pub coefficients: Vec<f64>,
    /// The linear limit state's reliability index.
    pub beta: f64,
    /// The four-branch system's branch offset.
    pub k: f64,
}

fn need(value: Option<f64>, path: &str, function: &str) -> Result<f64, InputError> {
    let v = value.ok_or_else(|| {
        InputError::new(
            path,
            "(absent)",
            format!("is required by function = \"{function}\""),
        )
    })?;
    if !v.is_finite() {
        return Err(InputError::new(path, v, "must be finite"));
    }
    Ok(v)
}

fn unused<T>(value: &Option<T>, path: &str, function: &str) -> Result<(), InputError> {
    match value {
        Some(_) => Err(InputError::new(
            path,
            "(given)",
            format!("is not a parameter of function = \"{function}\""),
        )),
        None => Ok(()),
    }
}

impl AnalyticModel {
    /// Validate `[analytic]`: the input count fits the function, its parameters are present and
    /// finite, and no parameter of another function is given (a typo would otherwise be ignored).
    pub fn build(a: &Analytic) -> Result<AnalyticModel, InputError> {
        let name = a.function.as_str();
        let d = a.x.len();
        if d == 0 || d > MAX_INPUTS {
            return Err(InputError::new(
                "analytic.x",
                format!("{d} values"),
                format!("must hold 1 to {MAX_INPUTS} inputs"),
            ));
        }
        if let Some((i, v)) = a.x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(InputError::new(
                format!("analytic.x.{i}"),
                v,
                "must be finite",
            ));
        }
        let coefficients_given = !a.coefficients.is_empty();
        let mut m = AnalyticModel {
            function: a.function,
            x: a.x.clone(),
            a: 0.0,
            b: 0.0,
            coefficients: a.coefficients.clone(),
            beta: 0.0,
            k: 0.0,
        };
        let fixed_dim = |n: usize| -> Result<(), InputError> {
            if d != n {
                return Err(InputError::new(
                    "analytic.x",
                    format!("{d} values"),
                    format!("function = \"{name}\" takes exactly {n} inputs"),
                ));
            }
            Ok(())
        };
        let with_coefficients = || -> Result<(), InputError> {
            if a.coefficients.len() != d {
                return Err(InputError::new(
                    "analytic.coefficients",
                    format!("{} values", a.coefficients.len()),
                    format!("function = \"{name}\" needs one coefficient per input ({d})"),
                ));
            }
            if let Some((i, v)) = a
                .coefficients
                .iter()
                .enumerate()
                .find(|(_, v)| !v.is_finite())
            {
                return Err(InputError::new(
                    format!("analytic.coefficients.{i}"),
                    v,
                    "must be finite",
                ));
            }
            Ok(())
        };
        let no_coefficients = || -> Result<(), InputError> {
            if coefficients_given {
                return Err(InputError::new(
                    "analytic.coefficients",
                    "(given)",
                    format!("is not a parameter of function = \"{name}\""),
                ));
            }
            Ok(())
        };
        match a.function {
            AnalyticFunction::Ishigami => {
                fixed_dim(3)?;
                no_coefficients()?;
                unused(&a.beta, "analytic.beta", name)?;
                unused(&a.k, "analytic.k", name)?;
                m.a = need(Some(a.a.unwrap_or(7.0)), "analytic.a", name)?;
                m.b = need(Some(a.b.unwrap_or(0.1)), "analytic.b", name)?;
            }
            AnalyticFunction::GFunction => {
                with_coefficients()?;
                unused(&a.a, "analytic.a", name)?;
                unused(&a.b, "analytic.b", name)?;
                unused(&a.beta, "analytic.beta", name)?;
                unused(&a.k, "analytic.k", name)?;
                if let Some((i, v)) = a.coefficients.iter().enumerate().find(|(_, v)| **v < 0.0) {
                    return Err(InputError::new(
                        format!("analytic.coefficients.{i}"),
                        v,
                        "the G-function's a_i must be >= 0",
                    ));
                }
            }
            AnalyticFunction::Linear => {
                with_coefficients()?;
                unused(&a.a, "analytic.a", name)?;
                unused(&a.b, "analytic.b", name)?;
                unused(&a.beta, "analytic.beta", name)?;
                unused(&a.k, "analytic.k", name)?;
            }
            AnalyticFunction::LimitLinear => {
                no_coefficients()?;
                unused(&a.a, "analytic.a", name)?;
                unused(&a.b, "analytic.b", name)?;
                unused(&a.k, "analytic.k", name)?;
                m.beta = need(a.beta, "analytic.beta", name)?;
            }
            AnalyticFunction::FourBranch => {
                fixed_dim(2)?;
                no_coefficients()?;
                unused(&a.a, "analytic.a", name)?;
                unused(&a.b, "analytic.b", name)?;
                unused(&a.beta, "analytic.beta", name)?;
                m.k = need(Some(a.k.unwrap_or(7.0)), "analytic.k", name)?;
            }
        }
        Ok(m)
    }

    /// The function's value at `self.x`.
    pub fn evaluate(&self) -> f64 {
        let x = &self.x;
        match self.function {
            // Ishigami and Homma (1990): y = sin x1 + a sin^2 x2 + b x3^4 sin x1, x_i ~ U(-pi, pi).
            AnalyticFunction::Ishigami => {
                x[0].sin() + self.a * x[1].sin().powi(2) + self.b * x[2].powi(4) * x[0].sin()
            }
            // Sobol's G-function: prod (|4 x_i - 2| + a_i) / (1 + a_i), x_i ~ U(0, 1).
            AnalyticFunction::GFunction => x
                .iter()
                .zip(&self.coefficients)
                .map(|(xi, ai)| ((4.0 * xi - 2.0).abs() + ai) / (1.0 + ai))
                .product(),
            AnalyticFunction::Linear => {
                x.iter().zip(&self.coefficients).map(|(xi, c)| xi * c).sum()
            }
            // g = beta - (x_1 + ... + x_d) / sqrt(d); with x ~ N(0, I), P(g < 0) = Phi(-beta).
            AnalyticFunction::LimitLinear => {
                self.beta - x.iter().sum::<f64>() / (x.len() as f64).sqrt()
            }
            // The four-branch series system (Waarts 2000; Au and Beck 2001's examples):
            // g = min of 3 + (x1 - x2)^2 / 10 -+ (x1 + x2) / sqrt 2 and (x1 - x2) +- k / sqrt 2.
            AnalyticFunction::FourBranch => {
                let (x1, x2) = (x[0], x[1]);
                let r2 = std::f64::consts::SQRT_2;
                let q = 0.1 * (x1 - x2).powi(2);
                let b1 = 3.0 + q - (x1 + x2) / r2;
                let b2 = 3.0 + q + (x1 + x2) / r2;
                let b3 = (x1 - x2) + self.k / r2;
                let b4 = (x2 - x1) + self.k / r2;
                b1.min(b2).min(b3).min(b4)
            }
        }
    }

    /// The run's summary: `analytic_y`, status `ok` (`diverged` if the value is not finite).
    pub fn summary(&self) -> Summary {
        let y = self.evaluate();
        if y.is_finite() {
            Summary {
                status: RunStatus::Ok,
                analytic_y: Some(y),
                ..Summary::default()
            }
        } else {
            Summary {
                status: RunStatus::Diverged,
                error: Some(format!("the analytic function's value is {y}")),
                ..Summary::default()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn model(function: AnalyticFunction, x: Vec<f64>) -> Analytic {
        Analytic {
            function,
            x,
            a: None,
            b: None,
            coefficients: Vec::new(),
            beta: None,
            k: None,
        }
    }

    #[test]
    fn ishigami_at_known_points() {
        let m = AnalyticModel::build(&model(
            AnalyticFunction::Ishigami,
            vec![PI / 2.0, PI / 2.0, 1.0],
        ))
        .unwrap();
        // sin(pi/2) + 7 sin^2(pi/2) + 0.1 * 1 * sin(pi/2) = 8.1
        assert!((m.evaluate() - 8.1).abs() < 1e-12);
        let m =
            AnalyticModel::build(&model(AnalyticFunction::Ishigami, vec![0.0, 0.0, 3.0])).unwrap();
        assert_eq!(m.evaluate(), 0.0);
    }

    #[test]
    fn g_function_is_one_at_the_quarter_points() {
        // |4 x - 2| = 1 at x = 1/4 and 3/4, so every factor is (1 + a) / (1 + a).
        let mut a = model(AnalyticFunction::GFunction, vec![0.25, 0.75, 0.25]);
        a.coefficients = vec![0.0, 1.0, 99.0];
        let m = AnalyticModel::build(&a).unwrap();
        assert!((m.evaluate() - 1.0).abs() < 1e-15);
        a.x = vec![0.0, 0.5, 0.5];
        // (2 + 0) / 1 * (0 + 1) / 2 * (0 + 99) / 100
        let m = AnalyticModel::build(&a).unwrap();
        assert!((m.evaluate() - 2.0 * 0.5 * 0.99).abs() < 1e-15);
    }

    #[test]
    fn linear_and_limit_linear() {
        let mut a = model(AnalyticFunction::Linear, vec![1.0, 2.0]);
        a.coefficients = vec![3.0, -1.0];
        assert_eq!(AnalyticModel::build(&a).unwrap().evaluate(), 1.0);
        let mut l = model(AnalyticFunction::LimitLinear, vec![1.0, 1.0, 1.0, 1.0]);
        l.beta = Some(3.0);
        assert_eq!(AnalyticModel::build(&l).unwrap().evaluate(), 1.0);
    }

    #[test]
    fn four_branch_at_the_origin_is_three() {
        let m = AnalyticModel::build(&model(AnalyticFunction::FourBranch, vec![0.0, 0.0])).unwrap();
        assert_eq!(m.evaluate(), 3.0);
        // On the diagonal x1 = x2 = t the first branch is 3 - sqrt(2) t: zero at t = 3 / sqrt 2.
        let t = 3.0 / std::f64::consts::SQRT_2;
        let m = AnalyticModel::build(&model(AnalyticFunction::FourBranch, vec![t, t])).unwrap();
        assert!(m.evaluate().abs() < 1e-12);
    }

    #[test]
    fn refusals_name_the_field() {
        let e = AnalyticModel::build(&model(AnalyticFunction::Ishigami, vec![0.0; 2])).unwrap_err();
        assert_eq!(e.path, "analytic.x");
        let e =
            AnalyticModel::build(&model(AnalyticFunction::LimitLinear, vec![0.0; 2])).unwrap_err();
        assert_eq!(e.path, "analytic.beta");
        let e =
            AnalyticModel::build(&model(AnalyticFunction::GFunction, vec![0.0; 2])).unwrap_err();
        assert_eq!(e.path, "analytic.coefficients");
        let mut a = model(AnalyticFunction::Ishigami, vec![0.0; 3]);
        a.beta = Some(1.0);
        assert_eq!(AnalyticModel::build(&a).unwrap_err().path, "analytic.beta");
        let e = AnalyticModel::build(&model(AnalyticFunction::Linear, vec![])).unwrap_err();
        assert_eq!(e.path, "analytic.x");
    }
}
