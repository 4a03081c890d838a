//! A study's results written out: `front.csv`, `evaluations.csv`, `hypervolume.csv`, a
//! robot file per front member, the Pareto plots, the chosen designs' turns and their
//! recording, and `design.md` (where the base robot stands).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::analysis::design::evaluate::Measured;
use crate::analysis::design::nsga::dominates;
use crate::analysis::design::run::{Evaluated, Plan, StudyResult};
use crate::analysis::design::study::Study;
use crate::error::InputError;
use crate::output::files::write_atomic;

fn header(study: &Study) -> Vec<String> {
    let mut h: Vec<String> = study.variables.iter().map(|(f, _, _)| f.clone()).collect();
    h.extend(study.objectives.iter().map(|o| o.column()));
    for c in &study.constraints {
        h.push(format!("margin_{}", c.objective.column()));
    }
    for extra in ["mass_kg", "line_length_m"] {
        if !h.iter().any(|c| c == extra) {
            h.push(extra.into());
        }
    }
    h
}

fn row(study: &Study, m: &Measured) -> Vec<String> {
    let num = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v}"));
    let mut r: Vec<String> = m.x.iter().map(|v| format!("{v}")).collect();
    for o in &study.objectives {
        r.push(num(m.values.get(&o.column()).copied().flatten()));
    }
    for c in &study.constraints {
        let v = m.values.get(&c.objective.column()).copied().flatten();
        let margin = v.map(|v| {
            let a = c.max.map_or(f64::INFINITY, |hi| hi - v);
            let b = c.min.map_or(f64::INFINITY, |lo| v - lo);
            a.min(b)
        });
        r.push(num(margin));
    }
    let have = |c: &str| study.objectives.iter().any(|o| o.column() == c);
    if !have("mass_kg") {
        r.push(num(Some(m.mass_kg).filter(|v| v.is_finite())));
    }
    if !have("line_length_m") {
        r.push(num(Some(m.line_length_m).filter(|v| v.is_finite())));
    }
    r
}

/// Writes a study's outputs into `out`: `front.csv` (the front, then the base robot's row),
/// `evaluations.csv`, `hypervolume.csv`, `robots/front-K.toml` and `design.md`. Returns
/// the files written.
pub fn write(study: &Study, result: &StudyResult, out: &Path) -> Result<Vec<PathBuf>, InputError> {
    let io = |p: &Path, e: std::io::Error| InputError::Io {
        path: p.to_owned(),
        message: format!("cannot write: {e}"),
    };
    std::fs::create_dir_all(out.join("robots")).map_err(|e| io(out, e))?;
    // A rerun into the same directory may have a smaller front or choose other designs:
    // the front files of an earlier run go first, so that every one left is this run's.
    for sub in ["robots", "turns"] {
        if let Ok(entries) = std::fs::read_dir(out.join(sub)) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if name.starts_with("front-") || name == "chosen.rrd" {
                    std::fs::remove_file(e.path()).map_err(|err| io(&e.path(), err))?;
                }
            }
        }
    }
    let mut files = Vec::new();
    let h = header(study);
    let mut front = format!("design,{}\n", h.join(","));
    for (k, &i) in result.front.iter().enumerate() {
        let _ = writeln!(
            front,
            "front-{k},{}",
            row(study, &result.evaluated[i].measured).join(",")
        );
    }
    let _ = writeln!(front, "base,{}", row(study, &result.base.measured).join(","));
    let path = out.join("front.csv");
    write_atomic(&path, |w| w.write_all(front.as_bytes()))?;
    files.push(path);

    let mut all = format!("generation,feasible,violation,{},why\n", h.join(","));
    for e in &result.evaluated {
        let why = e.measured.invalid.clone().unwrap_or_default().replace([',', '\n'], ";");
        let _ = writeln!(
            all,
            "{},{},{},{},{why}",
            e.generation,
            e.outcome.feasible(),
            e.outcome.violation,
            row(study, &e.measured).join(",")
        );
    }
    let path = out.join("evaluations.csv");
    write_atomic(&path, |w| w.write_all(all.as_bytes()))?;
    files.push(path);

    let mut hv = String::from("generation,hypervolume\n");
    for (g, v) in result.hypervolume.iter().enumerate() {
        let _ = writeln!(hv, "{g},{v}");
    }
    let path = out.join("hypervolume.csv");
    write_atomic(&path, |w| w.write_all(hv.as_bytes()))?;
    files.push(path);

    for (k, &i) in result.front.iter().enumerate() {
        let (mut table, _) = study
            .robot(&result.evaluated[i].measured.x)
            .map_err(|m| InputError::Cli {
                flag: "design".into(),
                message: m,
            })?;
        table.name = Some(format!("{}-front-{k}", study.name));
        let text = format!(
            "# Front member {k} of design study `{}`: load it with robot.file or --robot.\n{}",
            study.name,
            crate::spec::source::robot_to_toml(&table).map_err(|m| InputError::Cli {
                flag: "design".into(),
                message: m,
            })?
        );
        let path = out.join("robots").join(format!("front-{k}.toml"));
        write_atomic(&path, |w| w.write_all(text.as_bytes()))?;
        files.push(path);
    }
    files.extend(plots(study, result, out)?);
    files.extend(recordings(study, result, out)?);
    let path = out.join("design.md");
    let md = markdown(study, result);
    write_atomic(&path, |w| w.write_all(md.as_bytes()))?;
    files.push(path);
    Ok(files)
}

/// Where the base robot stands: on the front, or dominated by which front members and by
/// how much in each objective.
pub fn base_place(study: &Study, result: &StudyResult) -> String {
    let b = &result.base;
    if !b.outcome.feasible() {
        return format!(
            "The base robot does not satisfy the study (violation {:.3}: an impassable corner, a missing value or a constraint).",
            b.outcome.violation
        );
    }
    let by: Vec<usize> = result
        .front
        .iter()
        .copied()
        .filter(|&i| dominates(&result.evaluated[i].outcome, &b.outcome))
        .collect();
    if by.is_empty() {
        return "The base robot is on the front: no evaluated design dominates it.".into();
    }
    let mut s = format!(
        "The base robot is dominated by {} of the {} front members:",
        by.len(),
        result.front.len()
    );
    for &i in &by {
        let k = result.front.iter().position(|&f| f == i).unwrap_or(0);
        let diffs: Vec<String> = study
            .objectives
            .iter()
            .enumerate()
            .map(|(j, o)| {
                let (d, base) = (result.evaluated[i].outcome.objectives[j], b.outcome.objectives[j]);
                let (d, base) = if o.maximise { (-d, -base) } else { (d, base) };
                format!(
                    "{} {:+.4} ({:+.1}%)",
                    o.column(),
                    d - base,
                    100.0 * (d - base) / base.abs().max(1e-12)
                )
            })
            .collect();
        let _ = write!(s, "\n- front-{k}: {}", diffs.join(", "));
    }
    s
}

fn markdown(study: &Study, result: &StudyResult) -> String {
    let how = match result.plan {
        Plan::Search => format!(
            "{} generations of {}, seed {}",
            study.search.generations, study.search.population, study.search.seed
        ),
        Plan::Sample { points, shard } if shard.count == 1 => {
            format!("a Sobol sample of {points}, seed {}", study.search.seed)
        }
        Plan::Sample { points, shard } => format!(
            "shard {shard} of a Sobol sample of {points}, seed {}: the front of this shard's designs only; \
             `ameoba design merge` gives the whole sample's",
            study.search.seed
        ),
    };
    let mut s = format!(
        "# Design study `{}`\n\n{} designs evaluated ({how}), {} answers simulated \
         (the rest from the cache), {:.1} s: {:.2} s per design, {:.3} s per simulated answer.\n\n",
        study.name,
        result.evaluated.len(),
        result.simulated,
        result.wall_s,
        result.wall_s / result.evaluated.len().max(1) as f64,
        result.wall_s / result.simulated.max(1) as f64
    );
    let h = header(study);
    let _ = writeln!(s, "| design | {} |", h.join(" | "));
    let _ = writeln!(s, "|{}", "---|".repeat(h.len() + 1));
    let fmt = |r: Vec<String>| {
        r.iter()
            .map(|c| c.parse::<f64>().map_or(c.clone(), |v| format!("{v:.4}")))
            .collect::<Vec<_>>()
            .join(" | ")
    };
    for (label, k) in chosen(study, result) {
        let i = result.front[k];
        let _ = writeln!(
            s,
            "| front-{k} ({label}) | {} |",
            fmt(row(study, &result.evaluated[i].measured))
        );
    }
    let _ = writeln!(s, "| **base** | {} |", fmt(row(study, &result.base.measured)));
    let _ = writeln!(
        s,
        "\nThe extremes of each objective and the knee (the member nearest the ideal point, every objective\n\
         normalised over the front) of the {} front members; all of them are in `front.csv`.",
        result.front.len()
    );
    let _ = writeln!(s, "\n{}\n", base_place(study, result));
    let by_gen: BTreeMap<usize, f64> = result.hypervolume.iter().copied().enumerate().collect();
    let _ = writeln!(
        s,
        "Hypervolume of the front of every design evaluated up to each generation (for a sample, of the whole sample's; objectives normalised over every feasible design, reference 1.1): {}.",
        by_gen
            .values()
            .map(|v| format!("{v:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    s
}

/// One Pareto plot per pair of objectives (PNG and SVG): every feasible design evaluated,
/// the front highlighted, the base robot marked.
fn plots(study: &Study, result: &StudyResult, out: &Path) -> Result<Vec<PathBuf>, InputError> {
    use crate::output::plot::{Figure, Legend, Mark, Series, render};
    let value = |e: &Evaluated, k: usize| -> f64 {
        let o = &study.objectives[k];
        e.measured
            .values
            .get(&o.column())
            .copied()
            .flatten()
            .unwrap_or(f64::NAN)
    };
    let mut files = Vec::new();
    let m = study.objectives.len();
    for a in 0..m {
        for b in (a + 1)..m {
            let pts = |es: &mut dyn Iterator<Item = &Evaluated>| -> Vec<(f64, f64)> {
                es.map(|e| (value(e, a), value(e, b))).collect()
            };
            let mut front: Vec<(f64, f64)> = pts(&mut result.front.iter().map(|&i| &result.evaluated[i]));
            front.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.total_cmp(&q.1)));
            let goal = |k: usize| if study.objectives[k].maximise { "max" } else { "min" };
            // The legend in the corner with the fewest points.
            let all: Vec<(f64, f64)> = pts(&mut result.evaluated.iter().chain(std::iter::once(&result.base)))
                .into_iter()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            let (x0, x1) = all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.0), hi.max(p.0))
            });
            let (y0, y1) = all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.1), hi.max(p.1))
            });
            let count = |fx: &dyn Fn(f64) -> bool, fy: &dyn Fn(f64) -> bool| {
                all.iter()
                    .filter(|p| fx((p.0 - x0) / (x1 - x0).max(1e-12)) && fy((p.1 - y0) / (y1 - y0).max(1e-12)))
                    .count()
            };
            let legend = [
                (count(&|x| x > 0.55, &|y| y > 0.7), Legend::UpperRight),
                (count(&|x| x < 0.45, &|y| y > 0.7), Legend::UpperLeft),
                (count(&|x| x > 0.55, &|y| y < 0.3), Legend::LowerRight),
            ]
            .into_iter()
            .min_by_key(|c| c.0)
            .map_or(Legend::UpperRight, |c| c.1);
            let fig = Figure {
                title: format!(
                    "{}: {} against {}",
                    study.name,
                    study.objectives[b].column(),
                    study.objectives[a].column()
                ),
                x_label: format!("{} ({})", study.objectives[a].column(), goal(a)),
                y_label: format!("{} ({})", study.objectives[b].column(), goal(b)),
                series: vec![
                    Series {
                        name: "feasible designs evaluated".into(),
                        points: pts(&mut result.evaluated.iter().filter(|e| e.outcome.feasible())),
                        mark: Mark::Points,
                        color: Some(7),
                    },
                    Series {
                        name: "front".into(),
                        points: front,
                        mark: Mark::Points,
                        color: Some(1),
                    },
                    Series {
                        name: "base robot".into(),
                        points: vec![(value(&result.base, a), value(&result.base, b))],
                        mark: Mark::Crosses,
                        color: Some(0),
                    },
                ],
                equal_aspect: false,
                y_range: None,
                legend,
            };
            for ext in ["png", "svg"] {
                let path = out.join(format!(
                    "pareto-{}-{}.{ext}",
                    study.objectives[a].column().replace('@', "-at-"),
                    study.objectives[b].column().replace('@', "-at-")
                ));
                render(&fig, &path)?;
                files.push(path);
            }
        }
    }
    Ok(files)
}

/// The front members worth naming: the best in each objective and the knee, the member
/// nearest the ideal point with every objective normalised over the front. Indices into
/// `result.front`, each once, with what it is.
pub fn chosen(study: &Study, result: &StudyResult) -> Vec<(String, usize)> {
    let f: Vec<&Vec<f64>> = result
        .front
        .iter()
        .map(|&i| &result.evaluated[i].outcome.objectives)
        .collect();
    if f.is_empty() {
        return Vec::new();
    }
    let m = study.objectives.len();
    let mut out: Vec<(String, usize)> = Vec::new();
    for k in 0..m {
        let best = (0..f.len())
            .min_by(|&a, &b| f[a][k].total_cmp(&f[b][k]).then(a.cmp(&b)))
            .unwrap_or(0);
        let label = format!("best {}", study.objectives[k].column());
        match out.iter_mut().find(|(_, j)| *j == best) {
            Some(e) => e.0 = format!("{}, {label}", e.0),
            None => out.push((label, best)),
        }
    }
    let lo: Vec<f64> = (0..m)
        .map(|k| f.iter().map(|o| o[k]).fold(f64::INFINITY, f64::min))
        .collect();
    let hi: Vec<f64> = (0..m)
        .map(|k| f.iter().map(|o| o[k]).fold(f64::NEG_INFINITY, f64::max))
        .collect();
    let dist = |o: &[f64]| -> f64 {
        (0..m)
            .map(|k| {
                let span = hi[k] - lo[k];
                if span > 0.0 {
                    ((o[k] - lo[k]) / span).powi(2)
                } else {
                    0.0
                }
            })
            .sum()
    };
    let knee = (0..f.len())
        .min_by(|&a, &b| dist(f[a]).total_cmp(&dist(f[b])).then(a.cmp(&b)))
        .unwrap_or(0);
    match out.iter_mut().find(|(_, j)| *j == knee) {
        Some(e) => e.0 = format!("{}, knee", e.0),
        None => out.push(("knee".into(), knee)),
    }
    out
}

/// The chosen front members ([`chosen`]) turning through the study's first corner, each
/// the optimiser's winner for it: a scene that `ameoba run` replays
/// (`turns/front-K.toml`), and one Rerun recording of them all on the same corner
/// (`turns/chosen.rrd`).
fn recordings(study: &Study, result: &StudyResult, out: &Path) -> Result<Vec<PathBuf>, InputError> {
    let Some(c) = study.corners.first() else {
        return Ok(Vec::new());
    };
    let dir = out.join("turns");
    std::fs::create_dir_all(&dir).map_err(|e| InputError::Io {
        path: dir.clone(),
        message: format!("cannot create: {e}"),
    })?;
    let mut files = Vec::new();
    let mut tracks = Vec::new();
    let mut about = format!(
        "# Design study `{}`: chosen front members\n\nEach one's energy-optimal turn through B1 = {} m, B2 = {} m, alpha = {:.4} rad \
         (the study's first corner), simulated; every robot in its own colour on the same corner.\n\n",
        study.name, c.b1_m, c.b2_m, c.alpha_rad
    );
    for (label, k) in chosen(study, result) {
        let x = &result.evaluated[result.front[k]].measured.x;
        let Ok((mut table, robot)) = study.robot(x) else {
            continue;
        };
        table.name = Some(format!("{}-front-{k}", study.name));
        let corner = crate::analysis::optimize::Corner {
            robot: table,
            ground: crate::spec::scene::GroundKind::Patch,
            b1_m: c.b1_m,
            b2_m: c.b2_m,
            alpha_rad: c.alpha_rad,
            v_t_m_s: 1.0,
            tuning: None,
            sim: None,
        };
        let o = crate::analysis::optimize::optimize(&corner, &crate::analysis::optimize::Search::default())?;
        let Some(b) = o.best else { continue };
        let case = crate::analysis::optimize::turn_case(&robot, &corner, b.beta_rad, b.d1_m, b.d2_m);
        let mut scene = crate::analysis::optimize::manoeuvre_scene(&corner, &case, b.fold, None);
        scene.name = Some(format!("{} front-{k} ({label})", study.name));
        let text = format!(
            "# Front member {k} of design study `{}` ({label}): its energy-optimal turn through B1 = {} m, B2 = {} m, alpha = {:.4} rad.\n{}",
            study.name,
            c.b1_m,
            c.b2_m,
            c.alpha_rad,
            crate::spec::source::to_toml(&scene).map_err(|m| InputError::Cli {
                flag: "design".into(),
                message: m,
            })?
        );
        let path = dir.join(format!("front-{k}.toml"));
        write_atomic(&path, |w| w.write_all(text.as_bytes()))?;
        files.push(path);
        let model = crate::model::compile_generated(&format!("front-{k}.toml"), &scene, &[])?;
        let mut track = crate::output::record::overlay::Track::new(&format!("front-{k}"), &model);
        let run = crate::run::run_model_with(model, &mut track);
        let _ = writeln!(
            about,
            "- **front-{k}** ({label}): beta {:.3}pi, {}{}",
            b.beta_rad / std::f64::consts::PI,
            study
                .variables
                .iter()
                .zip(x)
                .map(|((f, _, _), v)| format!("{f} = {v:.4}"))
                .collect::<Vec<_>>()
                .join(", "),
            run.fault.as_ref().map_or(String::new(), |e| format!("; stopped: {e}"))
        );
        tracks.push(track);
    }
    if !tracks.is_empty() {
        let rrd = dir.join("chosen.rrd");
        files.push(crate::output::record::overlay::write_overlay(&rrd, &tracks, &about)?);
    }
    Ok(files)
}
