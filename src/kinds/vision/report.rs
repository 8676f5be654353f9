//! The vision table and verdicts, with the paper's section 5.3 numbers beside:
//! printed to stdout and written into the recording's summary as the same text.

use super::outcome::JobOutcome;
use crate::analysis::stats::late_effective_dims;
use crate::analysis::stats::mean_std;
use crate::run::of_method;
use crate::run::summary::header;
use crate::scenario::{EvalActions, Method, Scenario, VisionConfig};
use std::fmt::Write;
use std::time::Duration;

/// The paper's returns on 20 starts from the training range (PG, AMR-PG).
const PAPER_RETURN: [&str; 2] = ["257.6 ± 49.4", "263.7 ± 34.1"];
/// The paper's episodes with a collision from 20 widened starts x 5 seeds (PG, AMR-PG).
const PAPER_WIDENED_CONTACTS: [&str; 2] = ["5 of 100", "1 of 100"];

fn paper(suite: &str, m: Method) -> String {
    let i = usize::from(m == Method::Amr);
    match suite {
        "testing" => format!("return {}", PAPER_RETURN[i]),
        "widened" => format!("contact {}", PAPER_WIDENED_CONTACTS[i]),
        _ => "-".into(),
    }
}

/// The table as text: per suite and method, return (mean ± std over every episode of
/// every seed), success, episodes with a contact, contact steps, final geodesic
/// distance, path length, SPL; the paper's numbers beside.
pub fn table(
    scenario: &Scenario,
    cfg: &VisionConfig,
    outcomes: &[JobOutcome],
    suites: &[String],
) -> String {
    let mut t = String::new();
    let policy = match cfg.evaluate.actions {
        EvalActions::Greedy => "greedy policy (mean command)",
        EvalActions::Sampled => "sampled commands",
    };
    let _ = writeln!(
        t,
        "Vision navigation (mean ± std over all episodes of {} seed(s); {policy}; return = -cost, higher is better)",
        crate::run::untrained::seed_count(outcomes)
    );
    let _ = writeln!(
        t,
        "{:<16} {:<7} {:>16} {:>8} {:>10} {:>8} {:>9} {:>8} {:>6}   paper",
        "suite", "method", "return", "success", "contact", "c.steps", "geo left", "path m", "SPL"
    );
    for (si, suite) in suites.iter().enumerate() {
        for &m in &scenario.train.methods {
            let eps: Vec<_> = of_method(outcomes, m)
                .into_iter()
                .flat_map(|o| o.suites[si].episodes.iter())
                .collect();
            let n = eps.len().max(1) as f64;
            let returns: Vec<f64> = eps.iter().map(|e| e.ret).collect();
            let (r, rs) = mean_std(&returns);
            let success = eps.iter().filter(|e| e.success).count() as f64 / n;
            let touched = eps.iter().filter(|e| e.contact_steps > 0).count();
            let steps = eps.iter().map(|e| e.contact_steps as f64).sum::<f64>() / n;
            let geo = eps.iter().map(|e| e.final_geodesic).sum::<f64>() / n;
            let path = eps.iter().map(|e| e.path_length).sum::<f64>() / n;
            let spl = eps.iter().map(|e| e.spl()).sum::<f64>() / n;
            let _ = writeln!(
                t,
                "{:<16} {:<7} {:>16} {:>7.0}% {:>10} {:>8.1} {:>9.2} {:>8.2} {:>6.2}   {}",
                suite,
                m.label(),
                format!("{r:.1} ± {rs:.1}"),
                100.0 * success,
                format!("{touched} of {}", eps.len()),
                steps,
                geo,
                path,
                spl,
                paper(suite, m)
            );
        }
    }
    let _ = writeln!(
        t,
        "\nEffective memory dimension (100x rule; final, and median of the last tenth of training), of {}:",
        scenario.policy.memory_dim
    );
    for &m in &scenario.train.methods {
        let runs = of_method(outcomes, m);
        let finals: Vec<String> = runs.iter().map(|o| o.effective_dims.to_string()).collect();
        let late: Vec<String> = runs
            .iter()
            .map(|o| format!("{:.0}", late_effective_dims(&o.trained.checkpoint).0))
            .collect();
        let _ = writeln!(
            t,
            "  {:<7} final {}   late median {}   (paper: AMR-PG 34 of 100)",
            m.label(),
            finals.join(", "),
            late.join(", ")
        );
    }
    t
}

/// How many fewer dimensions AMR-PG keeps than PG on average, by the 100x rule.
// The size of the cut, not just its sign: one row dropped in one seed of five is not
// the paper's 100 -> 34.
fn memory_cut(pg: f64, amr: f64) -> String {
    if amr < pg {
        format!("{:.1} fewer by the 100x rule", pg - amr)
    } else {
        "no reduction by the 100x rule".to_string()
    }
}

/// What this run shows about the paper's claims, one line each (at this budget).
pub fn verdicts(scenario: &Scenario, outcomes: &[JobOutcome], suites: &[String]) -> Vec<String> {
    let mut v = Vec::new();
    let mean_dims = |m| {
        let r = of_method(outcomes, m);
        r.iter().map(|o| o.effective_dims as f64).sum::<f64>() / r.len().max(1) as f64
    };
    let d = scenario.policy.memory_dim;
    if scenario.train.methods.len() == 2 {
        let (pg, amr) = (mean_dims(Method::Pg), mean_dims(Method::Amr));
        v.push(format!(
            "memory: AMR-PG keeps {amr:.1} of {d} dimensions on average, PG {pg:.1} ({})",
            memory_cut(pg, amr)
        ));
        let suite_mean = |name: &str, m, f: &dyn Fn(&super::outcome::Episode) -> f64| {
            let si = suites.iter().position(|s| s == name)?;
            let eps: Vec<_> = of_method(outcomes, m)
                .into_iter()
                .flat_map(|o| o.suites[si].episodes.iter())
                .collect();
            Some(eps.iter().map(|e| f(e)).sum::<f64>() / eps.len().max(1) as f64)
        };
        if let (Some(pg), Some(amr)) = (
            suite_mean("testing", Method::Pg, &|e| e.ret),
            suite_mean("testing", Method::Amr, &|e| e.ret),
        ) {
            v.push(format!(
                "return on the testing starts: AMR-PG {amr:.1}, PG {pg:.1} (paper: 263.7 vs 257.6, no loss from the reduction)"
            ));
        }
        if let (Some(pg), Some(amr)) = (
            suite_mean("widened", Method::Pg, &|e| {
                (e.contact_steps > 0) as u8 as f64
            }),
            suite_mean("widened", Method::Amr, &|e| {
                (e.contact_steps > 0) as u8 as f64
            }),
        ) {
            v.push(format!(
                "widened starts: {:.0} % of AMR-PG's episodes touch something, {:.0} % of PG's (paper: 1 % vs 5 %)",
                100.0 * amr,
                100.0 * pg
            ));
        }
    }
    v
}

/// The recording's summary: header, table, verdicts.
pub fn markdown(
    scenario: &Scenario,
    cfg: &VisionConfig,
    table: &str,
    verdicts: &[String],
    elapsed: Duration,
) -> String {
    let cfg_line = format!(
        "camera {}x{}, horizon {}",
        cfg.camera.resolution[0], cfg.camera.resolution[1], cfg.horizon
    );
    let mut md = header(
        scenario,
        &cfg_line,
        verdicts,
        "Paper (5.3): AMR-PG 100 -> 34 memory dimensions over five seeds; return 263.7 ± 34.1 vs PG 257.6 ± 49.4 on 20 starts; from 20 widened starts AMR-PG collides once, PG five times.",
    );
    let _ = writeln!(
        md,
        "```\n{table}```\n\nelapsed {:.1} s",
        elapsed.as_secs_f64()
    );
    md
}

/// The hard reductions, when `[vision.prune]` is on: per pruned job the memory and
/// parameter footprint before and after, and per suite the return, success and
/// contacts of both networks (the return within `[vision.prune] cost_tolerance` of the
/// full one's or not: the return is the negative cost), with the largest command and
/// return differences. Empty when nothing was pruned.
pub fn pruned_table(cfg: &VisionConfig, outcomes: &[JobOutcome]) -> String {
    let tolerance = cfg.prune.cost_tolerance;
    let within = format!("within {}%", 100.0 * tolerance);
    let mut t = String::new();
    for o in outcomes {
        let Some(p) = &o.pruned else { continue };
        let tuned = p.tuned.as_ref();
        if t.is_empty() {
            let _ = writeln!(
                t,
                "\nHard reduction: the cut memory dimensions removed, every suite evaluated again{}\n{:<7} {:>4}  {:<16} {:>10} {:>12} {:>14} {:>9} {:>9} {:>10} {:>10}{}",
                if tuned.is_some() { ", then after fine-tuning the smaller network" } else { "" },
                "method", "seed", "suite", "memory", "return full", "return pruned", within, "contacts", "max |du|", "max |dR|",
                if tuned.is_some() { format!(" {:>13} {:>9}", "return tuned", "contacts") } else { String::new() }
            );
        }
        let _ = writeln!(t, "{}", p.footprint_line(&o.job));
        let (a, b) = p.footprint;
        let contacts = |r: &super::outcome::SuiteRun| {
            let touched = r.episodes.iter().filter(|e| e.contact_steps > 0).count();
            format!("{touched} of {}", r.episodes.len())
        };
        for (i, ((run, command, ret), full)) in p.suites.iter().zip(&o.suites).enumerate() {
            let (before, after) = (full.mean(|e| e.ret), run.mean(|e| e.ret));
            let same = (after - before).abs() <= tolerance * before.abs();
            let tuned = tuned.map_or(String::new(), |c| {
                let s = &c.suites[i];
                format!(" {:>13.1} {:>9}", s.mean(|e| e.ret), contacts(s))
            });
            let _ = writeln!(
                t,
                "{:<7} {:>4}  {:<16} {:>10} {:>12.1} {:>14.1} {:>9} {:>9} {:>10.2e} {:>10.2e}{tuned}",
                o.job.method.label(),
                o.job.seed,
                run.suite,
                format!("{} -> {}", a.memory_floats, b.memory_floats),
                before,
                after,
                if same { "yes" } else { "no" },
                contacts(run),
                command,
                ret
            );
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::memory_cut;

    #[test]
    fn the_memory_verdict_states_the_size_of_the_cut() {
        assert_eq!(memory_cut(100.0, 99.8), "0.2 fewer by the 100x rule");
        assert_eq!(memory_cut(100.0, 34.0), "66.0 fewer by the 100x rule");
        assert_eq!(memory_cut(100.0, 100.0), "no reduction by the 100x rule");
        assert_eq!(memory_cut(99.0, 100.0), "no reduction by the 100x rule");
    }
}
