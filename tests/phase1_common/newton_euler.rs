//! The independent check of `model::extraction::kane`: full Newton-Euler with the contact forces solved
//! explicitly. Unknowns (a (3), lambda (per contact), f (per sticking friction unit)):
//!   M a - sum_i lambda_i (J_i - mu sigma Jt_u(i)) - sum_stick f_u Jt_u = F
//!   J_i a = -c_i                   (each active normal: g'' = 0)
//!   Jt_u a = -ct_u                 (each sticking unit: s' = 0)
//! J, c, Jt, ct come from the gap functions of `model::extraction::contact`, not from the status
//! parametrization Kane uses. A test harness (`phase1_kane_vs_ne.rs`), not part of the engine.

// Index loops over the contact units read as the equations above.
#![allow(clippy::needless_range_loop)]

use nalgebra::{SMatrix, SVector, Vector3};

use airdrop_mc::model::extraction::contact::ContactKin;
use airdrop_mc::model::extraction::kane::{ActiveSet, Friction, Inertia, Solution, MAX_ACTIVE};

pub fn solve(
    set: &ActiveSet,
    kin: &[ContactKin; MAX_ACTIVE],
    inertia: &Inertia,
    q_gen: &Vector3<f64>,
) -> Solution {
    let mdiag = inertia.m();
    let mu = inertia.friction;
    // Padded to 6 x 6 with identity rows for the unused unknowns.
    let mut a = SMatrix::<f64, 6, 6>::identity();
    let mut b = SVector::<f64, 6>::zeros();
    for r in 0..3 {
        a[(r, r)] = mdiag[r];
        b[r] = q_gen[r];
    }
    let mut stick_col = [usize::MAX; MAX_ACTIVE];
    let mut next = 3 + set.len;
    for unit in 0..set.units {
        if set.friction[unit] == Friction::Stick {
            stick_col[unit] = next;
            next += 1;
        }
    }
    if next > 6 {
        return Solution {
            acc: [f64::NAN; 3],
            lambda_n: [f64::NAN; MAX_ACTIVE],
            friction_n: [f64::NAN; MAX_ACTIVE],
            ok: false,
        };
    }
    for i in 0..set.len {
        let unit = set.unit_of(i);
        let lead = set.unit_lead(unit);
        let mut gen = kin[i].j;
        if let Friction::Slide(sigma) = set.friction[unit] {
            gen -= kin[lead].jt * (mu * sigma);
        }
        for r in 0..3 {
            a[(r, 3 + i)] = -gen[r];
        }
        // Constraint row: J_i a = -c_i.
        for col in 0..3 {
            a[(3 + i, col)] = kin[i].j[col];
        }
        a[(3 + i, 3 + i)] = 0.0;
        b[3 + i] = -kin[i].c;
    }
    for unit in 0..set.units {
        let col = stick_col[unit];
        if col == usize::MAX {
            continue;
        }
        let lead = set.unit_lead(unit);
        for r in 0..3 {
            a[(r, col)] = -kin[lead].jt[r];
        }
        for c in 0..3 {
            a[(col, c)] = kin[lead].jt[c];
        }
        a[(col, col)] = 0.0;
        b[col] = -kin[lead].ct;
    }
    let z = a.lu().solve(&b);
    let mut sol = Solution {
        acc: [f64::NAN; 3],
        lambda_n: [0.0; MAX_ACTIVE],
        friction_n: [0.0; MAX_ACTIVE],
        ok: z.is_some(),
    };
    if let Some(z) = z {
        sol.acc = [z[0], z[1], z[2]];
        for i in 0..set.len {
            sol.lambda_n[i] = z[3 + i];
        }
        for unit in 0..set.units {
            sol.friction_n[unit] = match set.friction[unit] {
                Friction::Stick => z[stick_col[unit]],
                Friction::Slide(sigma) => {
                    -mu * sigma
                        * (0..set.len)
                            .filter(|&i| set.unit_of(i) == unit)
                            .map(|i| z[3 + i])
                            .sum::<f64>()
                }
            };
        }
    }
    sol
}

/// Condition number (1-norm, from the explicit inverse) of the Newton-Euler matrix of `set`,
/// scaled so that every unknown is an acceleration (lambda / m, f / m) and every equation
/// reads in m/s^2 (the dynamic rows divided by the mass or inertia). The tests' round-off
/// tolerance: |error| <~ cond * eps * |solution| in those units.
pub fn condition_number(set: &ActiveSet, kin: &[ContactKin; MAX_ACTIVE], inertia: &Inertia) -> f64 {
    let mdiag = inertia.m();
    let mu = inertia.friction;
    let mut a = SMatrix::<f64, 6, 6>::identity();
    for r in 0..3 {
        a[(r, r)] = 1.0;
    }
    let mut next = 3 + set.len;
    let scale = mdiag[0];
    for i in 0..set.len {
        let unit = set.unit_of(i);
        let mut gen = kin[i].j;
        if let Friction::Slide(sigma) = set.friction[unit] {
            gen -= kin[set.unit_lead(unit)].jt * (mu * sigma);
        }
        for r in 0..3 {
            a[(r, 3 + i)] = -gen[r] * scale / mdiag[r];
            a[(3 + i, r)] = kin[i].j[r];
        }
        a[(3 + i, 3 + i)] = 0.0;
    }
    for unit in 0..set.units {
        if set.friction[unit] == Friction::Stick {
            let jt = kin[set.unit_lead(unit)].jt;
            for r in 0..3 {
                a[(r, next)] = -jt[r] * scale / mdiag[r];
                a[(next, r)] = jt[r];
            }
            a[(next, next)] = 0.0;
            next += 1;
        }
    }
    let norm1 = |m: &SMatrix<f64, 6, 6>| {
        (0..6)
            .map(|c| (0..6).map(|r| m[(r, c)].abs()).sum::<f64>())
            .fold(0.0, f64::max)
    };
    match a.try_inverse() {
        Some(inv) => norm1(&a) * norm1(&inv),
        None => f64::INFINITY,
    }
}
