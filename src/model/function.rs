//! Functions of one coordinate, as OpenSim models use them to drive a joint's axes, move a path
//! point or couple one coordinate to another: constants, linear functions, polynomials, SimmSpline
//! (OpenSim's cubic spline; NaturalCubicSpline is the same class in OpenSim 4.x), piecewise
//! linear functions and a scale times any of these. Each is evaluated exactly as OpenSim
//! defines it, value and first derivative, so that a joint driven by one sits where OpenSim puts
//! it. The argument is the coordinate's value inside the model (radians for an angle).

/// Two abscissae closer than this are one point (OpenSim's `ROUNDOFF_ERROR`): a spline at either
/// end returns the end's value itself.
const ROUNDOFF: f64 = 2e-13;

/// The smallest interval a spline divides by (OpenSim's `TINY_NUMBER`).
const TINY: f64 = 1e-7;

/// A function of one variable.
#[derive(Clone, Debug, PartialEq)]
pub enum Function {
    /// The same value everywhere.
    Constant(f64),
    /// slope·x + intercept.
    Linear {
        /// Slope.
        slope: f64,
        /// Value at 0.
        intercept: f64,
    },
    /// A polynomial, coefficients highest power first (as OpenSim's PolynomialFunction).
    Polynomial(Vec<f64>),
    /// OpenSim's SimmSpline through the points, extended linearly beyond them.
    Spline(Spline),
    /// Straight lines between the points, extended by the end segments' slopes.
    PiecewiseLinear {
        /// Abscissae, increasing.
        x: Vec<f64>,
        /// Values.
        y: Vec<f64>,
    },
    /// `scale` times another function.
    Multiplier {
        /// The factor.
        scale: f64,
        /// The function it multiplies.
        function: Box<Function>,
    },
}

impl Function {
    /// The identity x ↦ x, what an axis driven straight by its coordinate carries.
    pub const IDENTITY: Function = Function::Linear { slope: 1.0, intercept: 0.0 };

    /// The value at `x`.
    pub fn value(&self, x: f64) -> f64 {
        match self {
            Function::Constant(c) => *c,
            Function::Linear { slope, intercept } => slope * x + intercept,
            Function::Polynomial(c) => c.iter().fold(0.0, |acc, &a| acc * x + a),
            Function::Spline(s) => s.value(x),
            Function::PiecewiseLinear { x: xs, y } => {
                let k = segment(xs, x);
                y[k] + (x - xs[k]) * (y[k + 1] - y[k]) / (xs[k + 1] - xs[k])
            }
            Function::Multiplier { scale, function } => scale * function.value(x),
        }
    }

    /// The first derivative at `x`.
    pub fn derivative(&self, x: f64) -> f64 {
        match self {
            Function::Constant(_) => 0.0,
            Function::Linear { slope, .. } => *slope,
            Function::Polynomial(c) => {
                let n = c.len();
                c.iter()
                    .take(n.saturating_sub(1))
                    .enumerate()
                    .fold(0.0, |acc, (i, &a)| acc * x + a * (n - 1 - i) as f64)
            }
            Function::Spline(s) => s.derivative(x),
            Function::PiecewiseLinear { x: xs, y } => {
                let k = segment(xs, x);
                (y[k + 1] - y[k]) / (xs[k + 1] - xs[k])
            }
            Function::Multiplier { scale, function } => scale * function.derivative(x),
        }
    }

    /// Whether the function is x ↦ x: an axis it drives turns by its coordinate itself.
    pub fn is_identity(&self) -> bool {
        *self == Function::IDENTITY
    }

    /// Checks the points of a spline or piecewise linear function: at least two, as many values
    /// as abscissae, abscissae increasing. `Err` says what is wrong.
    pub fn check(&self) -> std::result::Result<(), String> {
        match self {
            Function::Spline(Spline { x, y, .. }) | Function::PiecewiseLinear { x, y } => check_points(x, y),
            Function::Multiplier { function, .. } => function.check(),
            Function::Polynomial(c) if c.is_empty() => Err("a polynomial needs at least one coefficient".into()),
            _ => Ok(()),
        }
    }
}

/// The index k of the segment [x_k, x_{k+1}] that holds `at`, the first or last beyond the ends.
fn segment(x: &[f64], at: f64) -> usize {
    let last = x.len() - 2;
    x[1..=last].partition_point(|&xi| xi < at).min(last)
}

fn check_points(x: &[f64], y: &[f64]) -> std::result::Result<(), String> {
    if x.len() != y.len() {
        return Err(format!("{} abscissae and {} values: they must pair up", x.len(), y.len()));
    }
    if x.len() < 2 {
        return Err(format!("{} point(s): at least two are needed", x.len()));
    }
    if let Some(k) = x.windows(2).position(|w| w[1] <= w[0]) {
        return Err(format!("abscissae must increase: x[{k}] = {} then x[{}] = {}", x[k], k + 1, x[k + 1]));
    }
    Ok(())
}

/// OpenSim's SimmSpline: the cubic spline of Forsythe, Malcolm & Moler, whose end conditions
/// match the third derivative of the cubic through the four points at each end (through
/// three points or two, the spline is a parabola or a line), extended beyond its ends by the
/// straight line of its end slope. Piece k is y_k + b_k·dx + c_k·dx² + d_k·dx³, dx = x − x_k.
#[derive(Clone, Debug, PartialEq)]
pub struct Spline {
    x: Vec<f64>,
    y: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
}

impl Spline {
    /// The spline through the points (`x` increasing, at least two points, as many `y`).
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> std::result::Result<Spline, String> {
        check_points(&x, &y)?;
        let (b, c, d) = fmm_coefficients(&x, &y);
        Ok(Spline { x, y, b, c, d })
    }

    /// The abscissae.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// The values at the abscissae.
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// Where `at` falls: beyond an end, at one (within [`ROUNDOFF`]), or on piece k.
    fn locate(&self, at: f64) -> Place {
        let n = self.x.len();
        if at < self.x[0] {
            Place::Beyond(0)
        } else if at > self.x[n - 1] {
            Place::Beyond(n - 1)
        } else if (at - self.x[0]).abs() <= ROUNDOFF {
            Place::At(0)
        } else if (at - self.x[n - 1]).abs() <= ROUNDOFF {
            Place::At(n - 1)
        } else {
            // The piece k with x_k < at ≤ x_{k+1} (at an interior knot OpenSim's bisection may
            // take the next piece; both give the knot's value to rounding).
            Place::Piece(self.x[1..n - 1].partition_point(|&xi| xi < at))
        }
    }

    /// The value at `at`.
    pub fn value(&self, at: f64) -> f64 {
        match self.locate(at) {
            Place::Beyond(end) => self.y[end] + (at - self.x[end]) * self.b[end],
            Place::At(end) => self.y[end],
            Place::Piece(k) => {
                let dx = at - self.x[k];
                self.y[k] + dx * (self.b[k] + dx * (self.c[k] + dx * self.d[k]))
            }
        }
    }

    /// The first derivative at `at`: the end slope at and beyond an end.
    pub fn derivative(&self, at: f64) -> f64 {
        match self.locate(at) {
            Place::Beyond(end) | Place::At(end) => self.b[end],
            Place::Piece(k) => {
                let dx = at - self.x[k];
                self.b[k] + dx * (2.0 * self.c[k] + 3.0 * dx * self.d[k])
            }
        }
    }
}

/// Where an abscissa falls on a spline.
enum Place {
    /// Beyond the end point of this index.
    Beyond(usize),
    /// At the end point of this index.
    At(usize),
    /// On the piece from this knot to the next.
    Piece(usize),
}

/// The coefficients b, c, d of the FMM spline through (x, y), n ≥ 2 points, as OpenSim's
/// `SimmSpline::calcCoefficients` computes them: σ_i = s''(x_i)/6 from a symmetric tridiagonal
/// system whose first and last rows match third divided differences, then each piece's
/// polynomial.
fn fmm_coefficients(x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = x.len();
    if n == 2 {
        let slope = (y[1] - y[0]) / (x[1] - x[0]).max(TINY);
        return (vec![slope; 2], vec![0.0; 2], vec![0.0; 2]);
    }
    // h_i = x_{i+1} − x_i; the system's diagonal, its off-diagonal h and right-hand side r.
    let h: Vec<f64> = x.windows(2).map(|w| (w[1] - w[0]).max(TINY)).collect();
    let slope: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
    let mut diag = vec![0.0; n];
    let mut r = vec![0.0; n];
    diag[0] = -h[0];
    diag[n - 1] = -h[n - 2];
    for i in 1..n - 1 {
        diag[i] = 2.0 * (h[i - 1] + h[i]);
        r[i] = slope[i] - slope[i - 1];
    }
    if n > 3 {
        // End conditions: the third derivative at each end from divided differences.
        let span = |a: usize, b: usize| (x[a] - x[b]).max(TINY);
        let first = r[2] / span(3, 1) - r[1] / span(2, 0);
        let last = r[n - 2] / span(n - 1, n - 3) - r[n - 3] / span(n - 2, n - 4);
        r[0] = first * h[0] * h[0] / span(3, 0);
        r[n - 1] = -last * h[n - 2] * h[n - 2] / span(n - 1, n - 4);
    }
    // Forward elimination, then back substitution: r becomes σ.
    for i in 1..n {
        let t = h[i - 1] / diag[i - 1];
        diag[i] -= t * h[i - 1];
        r[i] -= t * r[i - 1];
    }
    r[n - 1] /= diag[n - 1];
    for i in (0..n - 1).rev() {
        r[i] = (r[i] - h[i] * r[i + 1]) / diag[i];
    }
    let sigma = r;
    let mut b = vec![0.0; n];
    let mut c = vec![0.0; n];
    let mut d = vec![0.0; n];
    b[n - 1] = slope[n - 2] + h[n - 2] * (sigma[n - 2] + 2.0 * sigma[n - 1]);
    for i in 0..n - 1 {
        b[i] = slope[i] - h[i] * (sigma[i + 1] + 2.0 * sigma[i]);
        d[i] = (sigma[i + 1] - sigma[i]) / h[i];
        c[i] = 3.0 * sigma[i];
    }
    c[n - 1] = 3.0 * sigma[n - 1];
    d[n - 1] = d[n - 2];
    (b, c, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cubic through any four or more points is its own FMM spline (the end conditions match
    /// its third derivative), so the spline reproduces it, value and slope, between and at the
    /// knots; beyond them it goes on straight with the end slope.
    #[test]
    fn a_spline_through_a_cubic_is_the_cubic() {
        let cubic = |x: f64| 0.5 * x * x * x - 0.2 * x * x + 0.1 * x - 3.0;
        let slope = |x: f64| 1.5 * x * x - 0.4 * x + 0.1;
        let x = vec![-2.0, -1.1, -0.2, 0.0, 0.9, 1.5, 3.0];
        let s = Spline::new(x.clone(), x.iter().map(|&v| cubic(v)).collect()).unwrap();
        for k in 0..=100 {
            let at = -2.0 + 5.0 * k as f64 / 100.0;
            assert!((s.value(at) - cubic(at)).abs() < 1e-12, "{at}: {} vs {}", s.value(at), cubic(at));
            assert!((s.derivative(at) - slope(at)).abs() < 1e-11, "{at}");
        }
        assert!((s.value(4.0) - (cubic(3.0) + slope(3.0))).abs() < 1e-11);
        assert!((s.value(-3.0) - (cubic(-2.0) - slope(-2.0))).abs() < 1e-11);
        assert_eq!(s.derivative(4.0), s.derivative(3.0));
    }

    /// Two points: a straight line through them, everywhere.
    #[test]
    fn a_two_point_spline_is_a_line() {
        let s = Spline::new(vec![0.0, 1.0], vec![0.5, 2.0]).unwrap();
        for at in [-1.0, 0.0, 0.3, 1.0, 2.5] {
            assert!((s.value(at) - (0.5 + 1.5 * at)).abs() < 1e-15);
            assert_eq!(s.derivative(at), 1.5);
        }
    }

    /// The spline passes through its points, and its slope is continuous across each knot.
    #[test]
    fn a_spline_interpolates_with_a_continuous_slope() {
        let x = vec![-1.0, 0.0, 0.3, 1.0, 2.2];
        let y = vec![0.0, 1.0, 0.0, 2.0, -0.5];
        let s = Spline::new(x.clone(), y.clone()).unwrap();
        for (xi, yi) in x.iter().zip(&y) {
            assert!((s.value(*xi) - yi).abs() < 1e-14);
        }
        for &xi in &x[1..4] {
            let e = 1e-9;
            assert!((s.derivative(xi - e) - s.derivative(xi + e)).abs() < 1e-7, "{xi}");
        }
    }

    /// Polynomial coefficients run highest power first; the derivative is the polynomial's.
    #[test]
    fn polynomial_and_others() {
        let p = Function::Polynomial(vec![0.5, -0.2, 0.1, 3.0]);
        let x = 1.7;
        assert!((p.value(x) - (0.5 * x * x * x - 0.2 * x * x + 0.1 * x + 3.0)).abs() < 1e-14);
        assert!((p.derivative(x) - (1.5 * x * x - 0.4 * x + 0.1)).abs() < 1e-14);
        let m =
            Function::Multiplier { scale: 0.3, function: Box::new(Function::Linear { slope: 2.5, intercept: -0.7 }) };
        assert!((m.value(0.3) - 0.3 * 0.05).abs() < 1e-16);
        assert_eq!(m.derivative(9.0), 0.75);
        let pl = Function::PiecewiseLinear { x: vec![0.0, 1.0, 3.0], y: vec![0.0, 2.0, 1.0] };
        assert_eq!(pl.value(0.5), 1.0);
        assert_eq!(pl.value(2.0), 1.5);
        assert_eq!(pl.value(-1.0), -2.0);
        assert_eq!(pl.value(5.0), 0.0);
        assert_eq!(pl.derivative(4.0), -0.5);
        assert!(Function::IDENTITY.is_identity());
        assert_eq!(Function::Constant(0.42).derivative(1.0), 0.0);
    }

    #[test]
    fn bad_points_are_refused() {
        assert!(Spline::new(vec![0.0, 0.0], vec![1.0, 2.0]).unwrap_err().contains("increase"));
        assert!(Spline::new(vec![0.0], vec![1.0]).unwrap_err().contains("two"));
        assert!(Spline::new(vec![0.0, 1.0], vec![1.0]).unwrap_err().contains("pair"));
    }
}
