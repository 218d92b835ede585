//! `musclewrap fit`: reads points, fits a form, and prints its parameters, residual and a TOML
//! snippet that pastes into a model file (docs/model-format.md).

use std::fmt::Write;
use std::process::ExitCode;

use nalgebra::Vector3;

use crate::error::{Error, Result};
use crate::fit::{self, Convergence};

/// Arguments of `musclewrap fit`.
#[derive(clap::Args)]
pub struct Args {
    /// The form.
    #[arg(value_enum)]
    pub form: Form,
    /// A CSV of x,y,z per row (a header line is allowed); `-` for standard input.
    pub points: String,
    /// The line's polynomial order.
    #[arg(long, default_value_t = 2)]
    pub order: usize,
    /// Hold the ellipsoid's m_x at 0, as van der Helm does for the thorax.
    #[arg(long)]
    pub fix_mx0: bool,
}

/// Fits the form and prints the report; exit code 1 when an iterative fit did not converge.
pub fn run(args: &Args) -> Result<ExitCode> {
    let points = args.points.as_str();
    let text = if points == "-" {
        let mut t = String::new();
        std::io::Read::read_to_string(&mut std::io::stdin(), &mut t)
            .map_err(|source| Error::Io { path: "stdin".into(), source })?;
        t
    } else {
        std::fs::read_to_string(points).map_err(|source| Error::Io { path: points.into(), source })?
    };
    let pts = read_points(&text, points)?;
    let report = fit_report(args.form, &pts, args.order, args.fix_mx0)?;
    print!("{}", report.text);
    Ok(if report.converged { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

/// The forms `musclewrap fit` takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Form {
    /// Appendix A.
    Plane,
    /// Appendix B.
    Sphere,
    /// Appendix C.
    Ellipsoid,
    /// Appendix D.
    Cylinder,
    /// Appendix E.
    Line,
}

/// Reads x,y,z points, one per row, with or without a header line; blank lines skipped.
pub fn read_points(text: &str, source: &str) -> Result<Vec<Vector3<f64>>> {
    let mut points = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split([',', ';', '\t', ' ']).filter(|f| !f.is_empty()).collect();
        let values: std::result::Result<Vec<f64>, _> = fields.iter().map(|f| f.parse::<f64>()).collect();
        match values {
            Ok(v) if v.len() == 3 => {
                if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
                    return Err(Error::invalid(format!("{source} line {}", n + 1), bad, "coordinates must be finite"));
                }
                points.push(Vector3::new(v[0], v[1], v[2]));
            }
            // A header line (any non-numeric first line) is skipped.
            Err(_) if points.is_empty() && n == 0 => {}
            _ => return Err(Error::invalid(format!("{source} line {}", n + 1), line, "expected three numbers x,y,z")),
        }
    }
    Ok(points)
}

fn v(x: &Vector3<f64>) -> String {
    format!("[{:.4}, {:.4}, {:.4}]", x.x, x.y, x.z)
}

fn coeffs(c: &[f64]) -> String {
    format!("[{}]", c.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(", "))
}

/// A fit's report and whether its iterations converged (forms fitted in closed form always do).
pub struct FitReport {
    /// Parameters, ē, iterations and convergence, and a TOML snippet.
    pub text: String,
    /// Whether the fit converged.
    pub converged: bool,
}

/// Fits `form` to `points` and returns the report: parameters, ē, iterations and convergence,
/// and a TOML snippet (the body is left as `BODY` to fill in).
pub fn fit_report(form: Form, points: &[Vector3<f64>], order: usize, fix_mx0: bool) -> Result<FitReport> {
    let mut out = String::new();
    let mut converged = true;
    let w = &mut out;
    let mut conv = |w: &mut String, c: Convergence| {
        converged &= c.converged;
        let _ = writeln!(
            w,
            "iterations: {}{}",
            c.iterations,
            if c.converged { "" } else { "  (NOT CONVERGED: best estimate shown)" }
        );
    };
    match form {
        Form::Plane => {
            let f = fit::plane::fit_plane(points)?;
            let _ = writeln!(
                w,
                "plane (van der Helm, Appendix A)\nn: {}\nc: {}\nd: {}\nmean residual e: {:.4}",
                v(&f.normal),
                v(&f.centroid),
                v(&f.distribution),
                f.residual
            );
            let _ = writeln!(
                w,
                "\n# TOML: an attachment\norigin = {{ body = \"BODY\", plane = {{ centroid = {}, normal = {} }} }}",
                v(&f.centroid),
                v(&f.normal)
            );
        }
        Form::Sphere => {
            let f = fit::sphere::fit_sphere(points)?;
            let _ = writeln!(
                w,
                "sphere (van der Helm, Appendix B)\nm: {}\nr: {:.4}\nmean residual e: {:.4}",
                v(&f.centre),
                f.radius,
                f.residual
            );
            conv(w, f.convergence);
            let _ = writeln!(w, "\n# TOML: an obstacle\n[[obstacle]]\nname = \"sphere\"\nbody = \"BODY\"\ntype = \"sphere\"\nradius = {:.4}\nframe = {{ origin = {} }}", f.radius, v(&f.centre));
        }
        Form::Ellipsoid => {
            let f = fit::ellipsoid::fit_ellipsoid(points, fix_mx0)?;
            let _ = writeln!(
                w,
                "ellipsoid, axes along x, y, z (van der Helm, Appendix C){}\nm: {}\na: {}\nmean residual e: {:.4}",
                if fix_mx0 { ", m_x fixed at 0" } else { "" },
                v(&f.centre),
                v(&f.axes),
                f.residual
            );
            conv(w, f.convergence);
            let _ = writeln!(w, "\n# TOML: an obstacle\n[[obstacle]]\nname = \"ellipsoid\"\nbody = \"BODY\"\ntype = \"ellipsoid\"\nradii = {}\nframe = {{ origin = {}, x = [1.0, 0.0, 0.0], z = [0.0, 0.0, 1.0] }}", v(&f.axes), v(&f.centre));
        }
        Form::Cylinder => {
            let f = fit::cylinder::fit_cylinder(points)?;
            let _ = writeln!(w, "cylinder (van der Helm, Appendix D)\nx0, y0, z0: {}\nd: [{:.12}, {:.12}, {:.12}]\nr: {:.4}\nmean residual e: {:.4}", v(&f.origin), f.direction.x, f.direction.y, f.direction.z, f.radius, f.residual);
            conv(w, f.convergence);
            let _ = writeln!(w, "\n# TOML: an obstacle (choose the radius's sign for the wrapping direction)\n[[obstacle]]\nname = \"cylinder\"\nbody = \"BODY\"\ntype = \"cylinder\"\nradius = {:.4}\nframe = {{ origin = {}, z = [{:.12}, {:.12}, {:.12}] }}", f.radius, v(&f.origin), f.direction.x, f.direction.y, f.direction.z);
        }
        Form::Line => {
            let f = fit::line::fit_line(points, order)?;
            let _ = writeln!(w, "line of order {order} (van der Helm, Appendix E), t by chord length\nt_x: {}\nt_y: {}\nt_z: {}\nmean residual e: {:.4}", coeffs(&f.coefficients[0]), coeffs(&f.coefficients[1]), coeffs(&f.coefficients[2]), f.residual);
            let _ = writeln!(
                w,
                "\n# TOML: an attachment\norigin = {{ body = \"BODY\", line = {{ x = {}, y = {}, z = {} }} }}",
                coeffs(&f.coefficients[0]),
                coeffs(&f.coefficients[1]),
                coeffs(&f.coefficients[2])
            );
        }
    }
    Ok(FitReport { text: out, converged })
}
