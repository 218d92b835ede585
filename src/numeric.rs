//! Small numerical tools shared by the solvers and the fits.

/// The minimiser of a unimodal `f` on [lo, hi] by golden-section search, `iterations` steps
/// (each shrinks the bracket by 0.618), returned as the middle of the last bracket.
pub fn golden_section_min(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64, iterations: usize) -> f64 {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..iterations {
        let (a, b) = (hi - g * (hi - lo), lo + g * (hi - lo));
        if f(a) < f(b) {
            hi = b;
        } else {
            lo = a;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    #[test]
    fn golden_section_finds_a_parabola_s_minimum() {
        let x = super::golden_section_min(|x| (x - 0.3).powi(2), -1.0, 2.0, 80);
        assert!((x - 0.3).abs() < 1e-8, "{x}");
    }
}
