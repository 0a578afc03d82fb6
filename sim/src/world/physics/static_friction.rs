//! Static friction: wheels at rest hold with whatever force stops the machine within the
//! step, each up to its soil's strength; what a saturated wheel cannot hold the others take
//! (the force law alone has no memory and would let a parked machine creep at the
//! regularisation speed).

use super::WheelReport;

/// Replace the tangential forces of the wheels that stick (`stick[k]`: per axis,
/// longitudinal then lateral, the force that stops the wheel's share and its limit; see
/// `tyre_contact`) by their shares of the static force.
pub(super) fn hold(wheels: &mut [WheelReport; 3], stick: &[Option<[(f64, f64); 2]>; 3]) {
    for axis in 0..2 {
        let wants = stick.map(|s| s.map(|s| s[axis]));
        for (k, force) in share_static(&wants).into_iter().enumerate() {
            if let Some(force) = force {
                let f = &mut wheels[k].forces;
                if axis == 0 {
                    f.long_n = force;
                } else {
                    f.lat_n = force;
                }
            }
        }
    }
}

/// Static forces of the wheels that stick: each wants the force that stops its share of
/// the machine, within its limit; the deficit of saturated wheels goes to the others,
/// again within their limits. `None` for wheels that slide.
fn share_static<const N: usize>(wants: &[Option<(f64, f64)>; N]) -> [Option<f64>; N] {
    let mut out = wants.map(|w| w.map(|(want, limit)| want.clamp(-limit, limit)));
    let deficit: f64 = wants
        .iter()
        .zip(&out)
        .filter_map(|(w, o)| Some(w.as_ref()?.0 - (*o)?))
        .sum();
    let free: [bool; N] = std::array::from_fn(
        |k| matches!((wants[k], out[k]), (Some((_, limit)), Some(f)) if f.abs() < limit),
    );
    let n_free = free.iter().filter(|&&free| free).count();
    if deficit != 0.0 && n_free > 0 {
        let share = deficit / n_free as f64;
        for k in (0..N).filter(|&k| free[k]) {
            if let (Some((_, limit)), Some(f)) = (wants[k], out[k].as_mut()) {
                *f = (*f + share).clamp(-limit, limit);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::share_static;

    #[test]
    fn a_saturated_wheels_deficit_goes_to_the_others() {
        // Each wants 300 N; the first can give 100 N; the two others take 100 N more each.
        let out = share_static(&[
            Some((300.0, 100.0)),
            Some((300.0, 1000.0)),
            Some((300.0, 1000.0)),
        ]);
        assert_eq!(out, [Some(100.0), Some(400.0), Some(400.0)]);
        // Limits still hold; sliding wheels are left alone.
        let out = share_static(&[Some((300.0, 100.0)), Some((300.0, 350.0)), None]);
        assert_eq!(out, [Some(100.0), Some(350.0), None]);
        assert_eq!(share_static(&[Some((-50.0, 100.0))]), [Some(-50.0)]);
    }
}
