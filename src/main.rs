//! `bumpmux`: bit-true model, Verilog generator and verifier for a Phong / bump-mapping
//! pixel-shading unit (Peercy, Airey & Cabral 1997).

use anyhow::Result;
use clap::{Parser, Subcommand};
use hwmodel::{config, Resolved, Unit};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};

mod bench;
mod check_config;

#[derive(Parser)]
#[command(
    name = "bumpmux",
    version,
    about = "Bit-true model and Verilog generator for a Phong / bump-mapping pixel-shading unit",
    long_about = "bumpmux models three pixel-shading units bit for bit from a TOML width config:\n\
  phong     per-pixel Phong lighting (interpolate N, L, H; normalize; dot; specular power)\n\
  proposed  phong plus one multiplexer that feeds a filtered tangent-space normal-map texel\n\
            to the N normalizer (bump mapping at Phong cost, Peercy et al. 1997)\n\
  classic   phong plus Blinn's perturbation N + Fu(N x Pv) + Fv(Pu x N) in wide formats\n\n\
Every block's datapath is written once; the same code is the model and the netlist."
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Write test vectors and their bit-true expected outputs as $readmemh hex files.
    ///
    /// DIR receives inputs.hex (one vector per line, all input ports concatenated, first
    /// port in the top bits), expected.hex (r, g, b codes concatenated the same way),
    /// layout.json (the ports, widths and bit offsets) and summary.json (error against the
    /// f64 reference). The extremes set comes first, then COUNT random vectors. Output is
    /// streamed: memory stays flat for any count.
    Vectors {
        /// Width config (TOML).
        #[arg(long, short)]
        config: PathBuf,
        /// Unit to model: phong, proposed or classic.
        #[arg(long, short)]
        unit: Unit,
        /// Random vectors after the extremes set.
        #[arg(long, short = 'n', default_value_t = 100_000)]
        count: u64,
        /// Seed of the random stream (the same seed gives the same files).
        #[arg(long, short, default_value_t = 1)]
        seed: u64,
        /// Output directory.
        #[arg(long, short, default_value = "out/vectors")]
        out: PathBuf,
    },
    /// Measure fragments per second of the model's readings against an f32 shader.
    ///
    /// All readings run on the same random fragments, interleaved round by round in one
    /// process; figures are medians and ratios against the f32 glam shader.
    Bench {
        /// Width config (TOML).
        #[arg(long, short, default_value = "configs/default.toml")]
        config: PathBuf,
        #[arg(long, short, default_value = "proposed")]
        unit: Unit,
        /// Fragments per round.
        #[arg(long, default_value_t = 20_000)]
        fragments: usize,
        #[arg(long, default_value_t = 7)]
        rounds: usize,
    },
    /// Validate a config and print the resolved format of every node of each unit.
    CheckConfig {
        /// Width config (TOML).
        config: PathBuf,
        /// List every node instead of grouping repeated ones.
        #[arg(long)]
        all: bool,
    },
}

fn load(path: &Path) -> Result<Resolved> {
    Ok(config::load(path)?)
}

fn progress(total: u64, what: &str) -> ProgressBar {
    if total < 200_000 {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(total);
    pb.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({per_sec}, eta {eta})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    pb.set_message(what.to_string());
    pb
}

fn cmd_vectors(config: &Path, unit: Unit, count: u64, seed: u64, out: &Path) -> Result<()> {
    let cfg = load(config)?;
    let pb = progress(count, "vectors");
    let start = std::time::Instant::now();
    let (layout, summary) =
        hwmodel::vectors::write_set(&cfg, unit, count, seed, out, &|n| pb.set_position(n))?;
    pb.finish_and_clear();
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
    Ok(())
}

fn main() {
    let cli = Cli::parse();
    let r = match &cli.cmd {
        Cmd::Vectors {
            config,
            unit,
            count,
            seed,
            out,
        } => cmd_vectors(config, *unit, *count, *seed, out),
        Cmd::Bench {
            config,
            unit,
            fragments,
            rounds,
        } => load(config).and_then(|cfg| {
            let r = bench::run(&cfg, *unit, *fragments, *rounds)?;
            bench::print(&cfg, *unit, &r);
            Ok(())
        }),
        Cmd::CheckConfig { config, all } => {
            load(config).and_then(|cfg| check_config::run(&cfg, *all))
        }
    };
    if let Err(e) = r {
        eprintln!("error: {e:#}");
        std::process::exit(1);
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
