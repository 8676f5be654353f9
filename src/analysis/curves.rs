//! A training run's curves as a short table: each row the mean of every curve over
//! one stretch of epochs, so a run of thousands of epochs reads in a dozen lines.

/// The curves `(name, value per epoch)` in `rows` stretches of equal length (the
/// last one takes the remainder), one line per stretch, the epochs it covers first.
pub fn curve_table(curves: &[(String, Vec<f64>)], rows: usize) -> String {
    let epochs = curves.iter().map(|(_, v)| v.len()).min().unwrap_or(0);
    if epochs == 0 || rows == 0 {
        return String::new();
    }
    let rows = rows.min(epochs);
    let width = |n: &str| n.len().max(10);
    let mut out = format!("{:>11}", "epochs");
    for (name, _) in curves {
        out += &format!("  {:>w$}", name, w = width(name));
    }
    out.push('\n');
    let stretch = epochs / rows;
    for r in 0..rows {
        let from = r * stretch;
        let to = if r + 1 == rows {
            epochs
        } else {
            from + stretch
        };
        out += &format!("{:>11}", format!("{from}-{}", to - 1));
        for (name, v) in curves {
            let mean = v[from..to].iter().sum::<f64>() / (to - from) as f64;
            out += &format!("  {:>w$}", short(mean), w = width(name));
        }
        out.push('\n');
    }
    out
}

/// Four significant digits without an exponent for the values curves hold.
fn short(x: f64) -> String {
    let a = x.abs();
    if a >= 1000.0 || a == 0.0 {
        format!("{x:.1}")
    } else if a >= 1.0 {
        format!("{x:.3}")
    } else {
        format!("{x:.4}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stretches_cover_every_epoch_once() {
        let curves = vec![
            ("return".to_owned(), (0..10).map(f64::from).collect()),
            ("dims".to_owned(), vec![5.0; 10]),
        ];
        let t = curve_table(&curves, 3);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 4, "{t}");
        // 0-2 -> 1, 3-5 -> 4, 6-9 -> 7.5: the last stretch takes the remainder.
        assert!(lines[1].trim_start().starts_with("0-2") && lines[1].contains("1.000"));
        assert!(lines[2].contains("3-5") && lines[2].contains("4.000"));
        assert!(lines[3].contains("6-9") && lines[3].contains("7.500"));
        assert!(lines.iter().skip(1).all(|l| l.contains("5.000")));
    }

    #[test]
    fn no_epochs_no_table() {
        assert_eq!(curve_table(&[("x".to_owned(), vec![])], 5), "");
        assert_eq!(curve_table(&[("x".to_owned(), vec![1.0])], 0), "");
    }
}
