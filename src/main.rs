//! `bumpmux`: bit-true model, Verilog generator and verifier for a Phong / bump-mapping
//! pixel-shading unit (Peercy, Airey & Cabral 1997).

use anyhow::Result;
use clap::Parser;
use hwmodel::{config, Unit};
use std::path::{Path, PathBuf};

mod charts;
mod check_config;
mod cli;
mod plot;
mod render;
mod rtl;

use cli::{Cli, Cmd};
use explore::{area, attribute, bench, clocks, fit, reliability, soak, sweep, tradeoff};

fn config_arg(pos: &Option<PathBuf>, flag: &Option<PathBuf>) -> Result<PathBuf> {
    match (pos, flag) {
        (Some(p), None) | (None, Some(p)) => Ok(p.clone()),
        (Some(_), Some(_)) => {
            anyhow::bail!("give the config once, either as an argument or with --config")
        }
        (None, None) => anyhow::bail!("a config is required"),
    }
}

fn cmd_vectors(
    config: &Path,
    unit: Unit,
    count: u64,
    seed: u64,
    out: &Path,
    scene: Option<&Path>,
    setup: &explore::Setup,
) -> Result<()> {
    let cfg = explore::load(config, setup)?;
    let rows = match scene {
        Some(p) => Some(explore::scene_vectors(p, &cfg, unit, setup.limits)?),
        None => None,
    };
    let stream = match &rows {
        Some(r) => hwmodel::vectors::Stream::Given(r),
        None => hwmodel::vectors::Stream::Random { count, seed },
    };
    let count = rows.as_ref().map(|r| r.len() as u64).unwrap_or(count);
    let pb = explore::progress(count, "vectors");
    let start = std::time::Instant::now();
    let (layout, summary) =
        eda::flow::write_vectors(&cfg, unit, stream, out, &|n| pb.set_position(n))?;
    pb.finish_and_clear();
    // The expected outputs came from the compiled netlist reading: the model, the
    // definition, re-evaluates a sample of them.
    let every = rtl::MODEL_SAMPLE_EVERY;
    let set = eda::readings::VectorSet {
        dir: out,
        layout: &layout,
    };
    let (sampled, bad) = eda::readings::check_model_sample(&cfg, unit, set, every)?;
    if let Some(m) = bad {
        anyhow::bail!(
            "internal error: the compiled netlist reading disagrees with the model at {m}; \
             the files in {} are not to be trusted",
            out.display()
        );
    }
    let s = &summary.all;
    println!(
        "{} {}: {} vectors ({} extremes + {} random, seed {}) in {:.1} s -> {}",
        layout.config,
        unit,
        layout.vectors,
        layout.extremes,
        count,
        seed,
        start.elapsed().as_secs_f64(),
        out.display()
    );
    println!(
        "error vs f64 reference: max {} LSB, mean {:.4} LSB (r {:.4}, g {:.4}, b {:.4}), {:.2}% exact",
        s.max_err_lsb,
        s.channels.iter().map(|c| c.mean_err_lsb).sum::<f64>() / 3.0,
        s.channels[0].mean_err_lsb,
        s.channels[1].mean_err_lsb,
        s.channels[2].mean_err_lsb,
        s.exact_pct
    );
    println!(
        "extremes: max {} LSB over {} vectors; ports: {} input bits, {} output bits",
        summary.extremes.max_err_lsb, layout.extremes, layout.input_bits, layout.output_bits
    );
    println!(
        "expected outputs from the compiled netlist reading; the model agrees on {sampled} sampled vectors (1 in {every})"
    );
    Ok(())
}

fn main() {
    let cli = Cli::parse();
    if cli.force {
        for p in output_paths(&cli.cmd) {
            if let Err(e) = hwmodel::outfile::adopt(&p) {
                eprintln!("error: --force: taking over {}: {e}", p.display());
                std::process::exit(1);
            }
        }
    }
    let limits = config::Limits {
        allow_large: cli.allow_large,
    };
    let setup = match explore::Setup::new(limits, cli.liberty.as_deref(), &cli.dont_use) {
        Ok(s) => s
            .with_calibration_file(cli.calibration.as_deref())
            .with_placements(cli.placements),
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::exit(1);
        }
    };
    let load = |p: &Path| explore::load(p, &setup).map_err(anyhow::Error::from);
    // Ctrl-C or SIGTERM: delete the files still being written, so nothing half-written
    // remains, not even under a temporary name.
    let _ = ctrlc::set_handler(|| {
        hwmodel::outfile::remove_temporaries();
        eprintln!("interrupted: partial output files removed");
        std::process::exit(130);
    });
    let r = match &cli.cmd {
        Cmd::Vectors {
            config,
            unit,
            count,
            seed,
            out,
            scene,
        } => cmd_vectors(config, *unit, *count, *seed, out, scene.as_deref(), &setup),
        Cmd::Render {
            scene,
            config,
            out,
            units,
            gain,
        } => load(config).and_then(|cfg| {
            let out = render_out(scene, out);
            let o = render::RenderOpts {
                out: &out,
                units: units.clone(),
                gain: *gain,
            };
            render::cmd_render(&setup, scene, &cfg, &o).map(|_| ())
        }),
        Cmd::Bench {
            config,
            unit,
            fragments,
            rounds,
            sims,
            scene,
        } => load(config).and_then(|cfg| {
            if let Some(sc) = scene {
                let frags = explore::scene_vectors(sc, &cfg, *unit, setup.limits)?;
                let rows = bench::fidelity(&cfg, *unit, &frags, *rounds, *sims)?;
                print_out(&bench::fidelity_markdown(
                    &cfg,
                    *unit,
                    &sc.display().to_string(),
                    &rows,
                ));
                return Ok(());
            }
            let r = bench::run(&cfg, *unit, *fragments, *rounds, *sims)?;
            print_out(&bench::table(&cfg, *unit, &r));
            Ok(())
        }),
        Cmd::Gen {
            config_pos,
            config,
            unit,
            out,
        } => config_arg(config_pos, config).and_then(|c| {
            let cfg = load(&c)?;
            let units = unit.map(|u| vec![u]).unwrap_or_else(|| cfg.units.clone());
            rtl::cmd_gen(&cfg, &units, out, &setup.calibration_for(&cfg)?)
        }),
        Cmd::Verify {
            config_pos,
            config,
            unit,
            count,
            seed,
            sim,
            work,
            vcd,
            no_interp,
            scene,
        } => config_arg(config_pos, config).and_then(|c| {
            let cfg = load(&c)?;
            let sims: Vec<eda::sim::Simulator> = match sim.as_str() {
                "icarus" => vec![eda::sim::Simulator::Icarus],
                "verilator" => vec![eda::sim::Simulator::Verilator],
                _ => vec![eda::sim::Simulator::Icarus, eda::sim::Simulator::Verilator],
            };
            let units = unit.map(|u| vec![u]).unwrap_or_else(|| cfg.units.clone());
            let mut ok = true;
            for u in units {
                let w = work.join(&cfg.name).join(u.name());
                let o = rtl::VerifyOptions {
                    count: *count,
                    seed: *seed,
                    sims: &sims,
                    work: &w,
                    vcd: *vcd,
                    interp: !*no_interp,
                    scene: scene.as_deref(),
                    setup: &setup,
                };
                ok &= rtl::cmd_verify(&cfg, u, &o)?;
            }
            if !ok {
                anyhow::bail!("verification failed: the RTL disagrees with the model");
            }
            Ok(())
        }),
        Cmd::Area {
            config_pos,
            config,
            units,
            format,
            work,
            gate_level,
            report,
            series,
            flat_check,
            power,
            scene,
        } => config_arg(config_pos, config).and_then(|c| {
            let cfg = load(&c)?;
            let units = if units.is_empty() {
                cfg.units.clone()
            } else {
                units.clone()
            };
            let gates = gate_level.or(report.as_ref().map(|_| 20_000));
            let opts = area::AreaOpts {
                format,
                work: &work.join(&cfg.name),
                gate_level: gates.map(|n| ((n / 2000).max(1), n)),
                report: report.clone(),
                series: series.clone(),
                config_path: &c,
                flat_check: *flat_check,
                power: *power,
                power_scene: scene.as_deref(),
                setup: &setup,
                charts: &charts::Plotters,
                print: &print_out,
            };
            Ok(area::run(&cfg, &units, &opts)?)
        }),
        Cmd::Equiv {
            config,
            unit,
            block,
            all,
            limit,
            jobs,
            shard,
            fresh,
            work,
        } => load(config).and_then(|cfg| {
            let opts = eda::gates::ProofOptions {
                limit: std::time::Duration::from_secs(*limit),
                reuse_cached: !*fresh,
            };
            match (block, all) {
                (Some(b), _) => Ok(explore::equiv::equiv(&setup, &cfg, *unit, b, opts, work)
                    .map(|line| print_out(&line))?),
                (None, _) => {
                    // The table goes to stdout whatever the verdicts, so a report keeps an
                    // undecided row; then a block not proved makes the command fail.
                    let t = explore::equiv::equiv_all(&setup, &cfg, opts, *jobs, *shard, work)?;
                    print_out(&t.text);
                    if t.not_proved.is_empty() {
                        Ok(())
                    } else {
                        Err(anyhow::anyhow!("not proved: {}", t.not_proved.join(", ")))
                    }
                }
            }
        }),
        Cmd::Soak {
            configs,
            first,
            vectors,
            seed,
            jobs,
            icarus_every,
            gate_every,
            gate_cover,
            no_sim,
            work,
            keep,
            json,
            inject_fault,
        } => {
            let o = soak::SoakOpts {
                configs: *configs,
                first: *first,
                vectors: *vectors,
                seed: *seed,
                jobs: *jobs,
                icarus_every: *icarus_every,
                gate_every: *gate_every,
                gate_cover: *gate_cover,
                no_sim: *no_sim,
                work: work.clone(),
                keep: *keep,
                json: json.clone(),
                inject_fault: inject_fault.as_deref().map(|f| match f {
                    "rtl" => soak::Fault::Rtl,
                    _ => soak::Fault::Expected,
                }),
                setup: setup.clone(),
            };
            soak::run(&o).map_err(anyhow::Error::from).and_then(|s| {
                print_out(&soak::summary_text(&s));
                if s.disagreements.is_empty() {
                    Ok(())
                } else {
                    anyhow::bail!(
                        "{} disagreement(s); each is printed above with its reproduction command",
                        s.disagreements.len()
                    )
                }
            })
        }
        Cmd::Sweep {
            base,
            vary,
            scene,
            units,
            vectors,
            analytic,
            jobs,
            shard,
            out,
        } => (|| {
            let shard = match shard {
                Some(s) => Some(sweep::parse_shard(s)?),
                None => None,
            };
            let o = sweep::SweepOpts {
                base,
                axes: sweep::parse_axes(vary)?,
                scenes: scene.clone(),
                units: units.clone(),
                vectors: *vectors,
                analytic: *analytic,
                jobs: *jobs,
                shard: shard.unwrap_or((0, 1)),
                out,
                setup: &setup,
            };
            let pts = sweep::run(&o)?;
            print_out(&sweep::table(&pts));
            match shard {
                Some(s) => {
                    let p = sweep::write_shard(&pts, s, out)?;
                    eprintln!(
                        "wrote {}; join the slices with `bumpmux sweep-merge`",
                        p.display()
                    );
                }
                None => {
                    sweep::write_results(&pts, out, &charts::Plotters)?;
                    eprintln!(
                        "wrote {}/points.json, points.csv and the Pareto plots",
                        out.display()
                    );
                }
            }
            Ok(())
        })(),
        Cmd::Fit {
            scene,
            base,
            max_lsb,
            min_psnr,
            output_bits,
            rtl_vectors,
            work,
            out,
            unit,
            json,
            clock_ps,
        } => {
            let o = fit::FitOpts {
                clock_ps: *clock_ps,
                scenes: scene,
                base,
                max_lsb: *max_lsb,
                min_psnr: *min_psnr,
                output_bits: *output_bits,
                out,
                rtl_vectors: *rtl_vectors,
                work,
                unit: *unit,
                setup: &setup,
            };
            fit::run(&o).map_err(anyhow::Error::from).and_then(|r| {
                if let Some(j) = json {
                    hwmodel::outfile::write_atomic(
                        j,
                        (serde_json::to_string_pretty(&r)? + "\n").as_bytes(),
                    )
                    .map_err(|e| anyhow::anyhow!("writing {}: {e}", j.display()))?;
                }
                print_out(&fit::summary(&o, &r));
                Ok(())
            })
        }
        Cmd::Attribute {
            config,
            scene,
            units,
            widen,
            out,
        } => attribute::run(&setup, config, scene, units, *widen)
            .map_err(anyhow::Error::from)
            .and_then(|rows| {
                let md = attribute::markdown(&rows, *widen, &scene.display().to_string());
                print_out(&md);
                if let Some(p) = out {
                    hwmodel::outfile::write_atomic(p, md.as_bytes())
                        .map_err(|e| anyhow::anyhow!("writing {}: {e}", p.display()))?;
                    let j = p.with_extension("json");
                    hwmodel::outfile::write_atomic(
                        &j,
                        (serde_json::to_string_pretty(&rows)? + "\n").as_bytes(),
                    )
                    .map_err(|e| anyhow::anyhow!("writing {}: {e}", j.display()))?;
                }
                Ok(())
            }),
        Cmd::SweepMerge { inputs, out } => sweep::merge(inputs)
            .and_then(|pts| {
                sweep::write_results(&pts, out, &charts::Plotters)?;
                print_out(&sweep::table(&pts));
                Ok(())
            })
            .map_err(anyhow::Error::from),
        Cmd::ReliabilityReport {
            corpus,
            fuzz,
            soak,
            out,
        } => reliability::write(corpus, fuzz, soak, out).map_err(anyhow::Error::from),
        Cmd::SiliconReport {
            built_in,
            foundry,
            command,
            out,
        } => explore::silicon::write(built_in, foundry, command, out).map_err(anyhow::Error::from),
        Cmd::Clocks {
            config,
            clocks,
            out,
            work,
        } => load(config).and_then(|cfg| {
            let base = config::read_source(config)?.text;
            // The default series reaches down to the fastest clock that closes; a given one
            // is run as given.
            let (series, floor) = if clocks.is_empty() {
                (clocks::default_series(&cfg, &setup.calibration()?)?, true)
            } else {
                (
                    clocks.iter().map(|&c| (c > 0).then_some(c)).collect(),
                    false,
                )
            };
            let pts = clocks::run(
                &setup,
                &base,
                &cfg.name,
                &cfg.units,
                &series,
                floor,
                &work.join(&cfg.name),
            )?;
            let yosys = eda::tools::find(eda::tools::Tool::Yosys)?.version;
            let given = (!clocks.is_empty()).then_some(series.as_slice());
            let md = clocks::markdown(&cfg, &yosys, &setup, &pts, given)?;
            match out {
                Some(p) => hwmodel::outfile::write_atomic(p, md.as_bytes())
                    .map_err(|e| anyhow::anyhow!("writing {}: {e}", p.display())),
                None => {
                    print_out(&md);
                    Ok(())
                }
            }
        }),
        Cmd::Calibrate {
            configs,
            out,
            save,
            work,
        } => clocks::calibrate(&setup, configs, save.as_deref(), work)
            .map_err(anyhow::Error::from)
            .and_then(|md| match out {
                Some(p) => hwmodel::outfile::write_atomic(p, md.as_bytes())
                    .map_err(|e| anyhow::anyhow!("writing {}: {e}", p.display())),
                None => {
                    print_out(&md);
                    Ok(())
                }
            }),
        Cmd::TradeoffReport {
            sweep,
            fits,
            area_proposed,
            area_classic,
            fidelity,
            out,
        } => tradeoff::write(&tradeoff::TradeoffInputs {
            sweep,
            fits,
            area_proposed: area_proposed.as_deref(),
            area_classic: area_classic.as_deref(),
            fidelity,
            out,
            charts: &charts::Plotters,
        })
        .map_err(anyhow::Error::from),
        Cmd::CheckConfig { config, all } => {
            load(config).and_then(|cfg| check_config::run(&cfg, *all))
        }
    };
    if let Err(e) = r {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

/// `render`'s output directory: `--out`, else out/render/<scene>.
fn render_out(scene: &Path, out: &Option<PathBuf>) -> PathBuf {
    out.clone()
        .unwrap_or_else(|| PathBuf::from("out/render").join(scene.file_stem().unwrap_or_default()))
}

/// Where a command writes: what `--force` takes over.
fn output_paths(cmd: &Cmd) -> Vec<PathBuf> {
    let some = |p: &Option<PathBuf>| p.iter().cloned().collect::<Vec<_>>();
    match cmd {
        Cmd::Vectors { out, .. } | Cmd::Gen { out, .. } | Cmd::SweepMerge { out, .. } => {
            vec![out.clone()]
        }
        Cmd::ReliabilityReport { out, .. }
        | Cmd::TradeoffReport { out, .. }
        | Cmd::SiliconReport { out, .. } => vec![out.clone()],
        Cmd::Sweep { out, .. } => vec![out.clone()],
        Cmd::Verify { work, .. } | Cmd::Equiv { work, .. } => vec![work.clone()],
        Cmd::Render { out, scene, .. } => vec![render_out(scene, out)],
        Cmd::Area { work, report, .. } => [vec![work.clone()], some(report)].concat(),
        Cmd::Soak { work, json, .. } => [vec![work.clone()], some(json)].concat(),
        Cmd::Attribute { out, .. } => some(out),
        Cmd::Fit {
            work, out, json, ..
        } => [vec![work.clone(), out.clone()], some(json)].concat(),
        Cmd::Clocks { out, work, .. } | Cmd::Calibrate { out, work, .. } => {
            [vec![work.clone()], some(out)].concat()
        }
        Cmd::Bench { .. } | Cmd::CheckConfig { .. } => Vec::new(),
    }
}

/// Print to stdout; a closed pipe (`bumpmux ... | head`) ends the program quietly.
pub fn print_out(s: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(s.as_bytes()).and_then(|_| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: writing to stdout: {e}");
        std::process::exit(1);
    }
}
