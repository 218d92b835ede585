// Single sphere obstacle set (Appendix C). Twin of src/wrap/sphere.rs (wrap_sphere).
// Contract: p and s in the sphere frame, radius > 0.

fn wrap_sphere(radius: f32, p: vec3<f32>, s: vec3<f32>) -> Wrap {
    let rho_p = length(p);
    let rho_s = length(s);
    if (is_inside(rho_p, radius) || is_inside(rho_s, radius)) {
        return straight(p, s, STATUS_INSIDE, true);
    }
    // (C.3), or the frame-axis plane when O lies between P and S on one line.
    var n = cross(p, s);
    if (length(n) <= COLLINEAR_SINE * rho_p * rho_s) {
        if (dot(p, s) >= 0.0) {
            return straight(p, s, STATUS_STRAIGHT, false);
        }
        n = cross(p, vec3<f32>(0.0, 0.0, 1.0));
        if (length(n) <= COLLINEAR_SINE * rho_p) {
            n = cross(p, vec3<f32>(1.0, 0.0, 0.0));
        }
    }
    n = normalize(n);
    // (C.1), (C.2), (C.5)
    let ex = s / rho_s;
    let ey = cross(n, ex);
    let p2 = vec2<f32>(dot(p, ex), dot(p, ey));
    let s2 = vec2<f32>(rho_s, 0.0);
    // (C.6), (C.7)
    let q2 = tangent_from_start(p2, radius);
    let t2 = tangent_to_end(s2, radius);
    // (C.10)
    let angle = wrap_angle(q2.point, t2.point, radius);
    if (angle < 0.0) {
        return straight(p, s, STATUS_STRAIGHT, false);
    }
    // (C.9), (C.11) in its stable form
    let q = ex * q2.point.x + ey * q2.point.y;
    let t = ex * t2.point.x + ey * t2.point.y;
    let length = tangent_length(rho_p, radius) + radius * angle + tangent_length(rho_s, radius);
    return Wrap(length, STATUS_WRAPPED, false, q, t);
}
