//! The L-BFGS direction shared by both MaxEnt learners (tabular and grid).

use super::dot;

/// The quasi-Newton direction −H·g of the L-BFGS two-loop recursion (Nocedal & Wright,
/// Algorithm 7.4) from the stored pairs (s_k, y_k), oldest first, with the initial scaling
/// γ = sᵀy / yᵀy of the newest pair. With `free`, every vector is restricted to the free
/// coordinates (the others are 0: the projected L-BFGS of a box-constrained problem), and a
/// pair whose restricted curvature sᵀy is not positive is skipped.
pub(crate) fn direction(
    g: &[f64],
    s_hist: &[Vec<f64>],
    y_hist: &[Vec<f64>],
    free: Option<&[bool]>,
) -> Vec<f64> {
    let mask = |v: &[f64]| -> Vec<f64> {
        match free {
            None => v.to_vec(),
            Some(f) => v
                .iter()
                .zip(f)
                .map(|(x, &keep)| if keep { *x } else { 0.0 })
                .collect(),
        }
    };
    let mut q = mask(g);
    let mut alphas = Vec::with_capacity(s_hist.len());
    for (sv, yv) in s_hist.iter().zip(y_hist).rev() {
        let (sm, ym) = (mask(sv), mask(yv));
        let sy = dot(&sm, &ym);
        if sy <= 1e-300 {
            alphas.push(None);
            continue;
        }
        let rho = 1.0 / sy;
        let a = rho * dot(&sm, &q);
        q.iter_mut().zip(&ym).for_each(|(qi, yi)| *qi -= a * yi);
        alphas.push(Some((a, rho)));
    }
    if let (Some(sv), Some(yv)) = (s_hist.last(), y_hist.last()) {
        let (sm, ym) = (mask(sv), mask(yv));
        let yy = dot(&ym, &ym);
        if yy > 0.0 && dot(&sm, &ym) > 0.0 {
            let gamma = dot(&sm, &ym) / yy;
            q.iter_mut().for_each(|qi| *qi *= gamma);
        }
    }
    for ((sv, yv), ar) in s_hist.iter().zip(y_hist).zip(alphas.into_iter().rev()) {
        if let Some((a, rho)) = ar {
            let (sm, ym) = (mask(sv), mask(yv));
            let b = rho * dot(&ym, &q);
            q.iter_mut()
                .zip(&sm)
                .for_each(|(qi, si)| *qi += (a - b) * si);
        }
    }
    mask(&q).iter().map(|v| -v).collect()
}
