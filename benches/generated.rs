//! The generated mission the benchmarks share.

/// A script of `n` motions: joint moves and short lines around a ring of reachable poses above
/// a table, the yaw stepping through -30..30 deg. It starts with a joint move, since a line
/// cannot start from the zero position (the elbow is stretched there).
pub(crate) fn generated_script(n: usize) -> String {
    let mut text = String::from("table z 0mm\nspeed linear 80mm/s\nhome\n");
    for k in 1..n {
        let a = (k % 36) as f64 * 10.0;
        let (s, c) = a.to_radians().sin_cos();
        let (x, y) = (300.0 + 30.0 * c, 30.0 * s);
        let yaw = (k % 7) as f64 * 10.0 - 30.0;
        if k % 2 == 1 {
            text.push_str(&format!("moveJ p({x:.1}, {y:.1}, 180, 180, 0, {yaw})\n"));
        } else {
            text.push_str(&format!("moveL p({x:.1}, {y:.1}, 160, 180, 0, {yaw})\n"));
        }
    }
    text
}
