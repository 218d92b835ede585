// Single cylinder obstacle set (Appendix D). Twin of src/wrap/cylinder.rs (wrap_cylinder).
// Contract: p and s in the cylinder frame (axis = z), signed radius r != 0.

fn wrap_cylinder(r: f32, p: vec3<f32>, s: vec3<f32>) -> Wrap {
    // (D.1), (D.2)
    let q2 = tangent_from_start(p.xy, r);
    let t2 = tangent_to_end(s.xy, r);
    if (!q2.ok || !t2.ok) {
        return straight(p, s, STATUS_INSIDE, true);
    }
    let swept = swept_angle(q2.point, t2.point, r);
    if (swept > PI) {
        // (D.6): inactive; flag a straight line that cuts the cylinder.
        let cuts = is_inside(segment_distance_to_origin_2d(p.xy, s.xy), r);
        return straight(p, s, STATUS_STRAIGHT, cuts);
    }
    let pq = tangent_length(length(p.xy), r);
    let ts = tangent_length(length(s.xy), r);
    // (D.3) in its stable form
    let qt = abs(r) * swept;
    let total = pq + qt + ts;
    let dz = s.z - p.z;
    // (D.4), (D.5)
    var qz = p.z;
    var tz = s.z;
    if (total > 0.0) {
        qz = p.z + dz * pq / total;
        tz = s.z - dz * ts / total;
    }
    // (D.7): the unrolled path is one straight line.
    let length = sqrt(total * total + dz * dz);
    return Wrap(length, STATUS_WRAPPED, false, vec3<f32>(q2.point, qz), vec3<f32>(t2.point, tz));
}

// Whether f32 cannot hold this kind's answer (common.wgsl, f32_cannot_hold).
fn recheck_kind(kind: u32, radius: f32, p: vec3<f32>, s: vec3<f32>) -> bool {
    if (kind == KIND_SPHERE) {
        return f32_cannot_hold(dot(p, p), dot(s, s), radius);
    }
    if (kind == KIND_CYLINDER) {
        return f32_cannot_hold(dot(p.xy, p.xy), dot(s.xy, s.xy), radius);
    }
    return false;
}

// One obstacle set by kind, for the kernels that take several.
fn wrap_kind(kind: u32, radius: f32, p: vec3<f32>, s: vec3<f32>) -> Wrap {
    if (kind == KIND_SPHERE) {
        return wrap_sphere(radius, p, s);
    }
    if (kind == KIND_CYLINDER) {
        return wrap_cylinder(radius, p, s);
    }
    return straight(p, s, STATUS_STRAIGHT, false);
}
