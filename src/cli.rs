//! The command line: every subcommand, its arguments and its `--help` text.

use clap::{Parser, Subcommand};
use hwmodel::Unit;
use std::path::PathBuf;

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
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) cmd: Cmd,
    /// Accept configs and scenes past the size bounds: tables past 16 address bits, a
    /// unit estimated past 1M GE (configs/wide.toml is 0.4M), scenes past 16M pixels over
    /// all frames.
    #[arg(long, global = true)]
    pub(crate) allow_large: bool,
    /// Overwrite files that bumpmux did not write, or that were edited since it wrote
    /// them (each output directory's .bumpmux-files lists what bumpmux wrote there):
    /// the files at this command's output paths (--out, --work, --report, --json, and a
    /// report's charts beside it) are taken over first.
    #[arg(long, global = true)]
    pub(crate) force: bool,
    /// Synthesize against this Liberty cell library instead of the built-in one
    /// (lib/bumpmux_ge.lib); also $BUMPMUX_LIBERTY. Scalar or NLDM tables, plain or
    /// gzipped (a foundry library such as sky130 works as it is). It needs an inverter, a
    /// 2-input NAND (whose area is the GE unit of every report) and a rising-edge D
    /// flip-flop. Areas are reported in the library's unit (µm²) and in GE.
    #[arg(long, global = true, value_name = "FILE")]
    pub(crate) liberty: Option<PathBuf>,
    /// Keep cells whose names match this glob out of synthesis (repeatable), beside the
    /// library's own dont_use cells and the defaults: isolation, probe, tap, fill, decap,
    /// diode, clock-buffer and delay cells. Reports list what was excluded.
    #[arg(long = "dont-use", global = true, value_name = "PATTERN")]
    pub(crate) dont_use: Vec<String>,
    /// Read the delay model's fit to the library from this file (written by `bumpmux
    /// calibrate --save`) instead of the cache. Clock targets (`pipeline.clock_ps`) are in
    /// picoseconds of the library in use; the fit is what places registers for them.
    #[arg(long, global = true, value_name = "FILE")]
    pub(crate) calibration: Option<PathBuf>,
    /// Timing closure's effort: at most N register placements per unit (each one
    /// synthesized and timed by OpenSTA) before a missed clock target is reported; 1
    /// reports the first placement as it is.
    #[arg(long, global = true, value_name = "N", default_value_t = explore::synthesis::MAX_PLACEMENTS,
          value_parser = clap::builder::TypedValueParser::map(clap::value_parser!(u16).range(1..=100), usize::from))]
    pub(crate) placements: usize,
}

#[derive(Subcommand)]
pub(crate) enum Cmd {
    /// Write test vectors and their bit-true expected outputs as $readmemh hex files.
    ///
    /// DIR receives inputs.hex (one vector per line, all input ports concatenated, first
    /// port in the top bits), expected.hex (r, g, b codes concatenated the same way),
    /// layout.json (the ports, widths and bit offsets) and summary.json (error against the
    /// f64 reference). The extremes set comes first, then COUNT random vectors. Output is
    /// streamed: memory stays flat for any count.
    Vectors {
        /// Width config: a TOML file, or a built-in (default, wide, minimal, pipelined,
        /// texel8).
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
        /// Write a scene's fragments (every covered pixel of every frame) instead of
        /// random vectors; --count and --seed are then unused.
        #[arg(long)]
        scene: Option<PathBuf>,
    },
    /// Generate Verilog for the config's units (or one unit), with testbenches.
    ///
    /// Writes DIR/<unit>/<module>.v (one module per file), tb_<unit>.v and files.f (the
    /// RTL files in order). The output is byte-identical for the same config; each file's
    /// header names the generator version and the config's hash.
    Gen {
        /// Width config: a TOML file, or a built-in (default, wide, minimal, pipelined,
        /// texel8); may
        /// also be given with --config.
        #[arg(value_name = "CONFIG", required_unless_present = "config")]
        config_pos: Option<PathBuf>,
        #[arg(long, short)]
        config: Option<PathBuf>,
        /// Only this unit (default: every unit the config enables).
        #[arg(long, short)]
        unit: Option<Unit>,
        #[arg(long, short, default_value = "out/rtl")]
        out: PathBuf,
    },
    /// Run bit-true vectors through the RTL in Icarus Verilog and/or Verilator.
    ///
    /// Writes vectors (extremes + COUNT random) with the expected outputs from the compiled
    /// netlist reading, re-evaluates one in 61 with the model (the definition), lints the
    /// RTL with `verilator --lint-only -Wall`, simulates, and compares every output bit
    /// for bit. Exits non-zero on any mismatch, printing the
    /// first one with its inputs and the command that reproduces it.
    Verify {
        /// Width config: a TOML file, or a built-in (default, wide, minimal, pipelined,
        /// texel8); may
        /// also be given with --config.
        #[arg(value_name = "CONFIG", required_unless_present = "config")]
        config_pos: Option<PathBuf>,
        #[arg(long, short)]
        config: Option<PathBuf>,
        /// Unit to verify (default: every unit the config enables).
        #[arg(long, short)]
        unit: Option<Unit>,
        #[arg(long, short = 'n', default_value_t = 100_000)]
        count: u64,
        #[arg(long, short, default_value_t = 1)]
        seed: u64,
        /// Simulator: icarus, verilator or both.
        #[arg(long, default_value = "both", value_parser = ["icarus", "verilator", "both"])]
        sim: String,
        /// Work directory (kept, for reproduction).
        #[arg(long, default_value = "out/verify")]
        work: PathBuf,
        /// On a mismatch, dump a VCD around the first failure (Icarus).
        #[arg(long)]
        vcd: bool,
        /// Skip re-evaluating a sample of the expected outputs with the model.
        #[arg(long)]
        no_interp: bool,
        /// Run a scene's fragments (real scene traffic) instead of random vectors.
        #[arg(long)]
        scene: Option<PathBuf>,
    },
    /// Render a scene with the f64 reference and the bit-true units.
    ///
    /// Writes to DIR: reference.png, <unit>.png, <unit>_reference.png, <unit>_error.png
    /// (|bit-true − reference| amplified), <unit>_frame<k>.png for a moving light,
    /// contact_sheet.png (all side by side, labelled), normal_map.png (level 0),
    /// normal_map_mips.png (the mip chain), height_map.png,
    /// metrics.json and metrics.md (PSNR, max LSB, % exact, shading-normal angle error).
    /// Prints the metrics and the throughput of each reading.
    Render {
        /// Scene (TOML), e.g. configs/scenes/brick_wall.toml.
        #[arg(long, short)]
        scene: PathBuf,
        /// Width config: a TOML file, or a built-in (default, wide, minimal, pipelined,
        /// texel8).
        #[arg(long, short, default_value = "default")]
        config: PathBuf,
        /// Output directory (default: out/render/<scene>).
        #[arg(long, short)]
        out: Option<PathBuf>,
        /// Units, comma-separated (default: every unit the config enables).
        #[arg(long, value_delimiter = ',')]
        units: Vec<Unit>,
        /// Error-map gain: one output LSB shows as this many grey levels.
        #[arg(long, default_value_t = 32.0)]
        gain: f64,
    },
    /// Synthesize the units with Yosys and report cells, GE, transistors and depth.
    ///
    /// Each distinct block module is synthesized once to lib/bumpmux_ge.lib (NAND2 gate
    /// equivalents), so proposed − phong is exactly the blocks that differ. The headline
    /// compares it with classic − phong, with the texture filter shared with colour
    /// texturing (the paper's assumption) and counted in full.
    Area {
        /// Width config: a TOML file, or a built-in (default, wide, minimal, pipelined,
        /// texel8); may
        /// also be given with --config.
        #[arg(value_name = "CONFIG", required_unless_present = "config")]
        config_pos: Option<PathBuf>,
        #[arg(long, short)]
        config: Option<PathBuf>,
        /// Units, comma-separated (default: every unit the config enables).
        #[arg(long, value_delimiter = ',')]
        units: Vec<Unit>,
        /// md, json or csv.
        #[arg(long, default_value = "md", value_parser = ["md", "json", "csv"])]
        format: String,
        /// Work directory for Yosys runs.
        #[arg(long, default_value = "out/area")]
        work: PathBuf,
        /// Also re-verify the gate-level netlists: run the extremes plus N random model
        /// vectors through every unit with its blocks replaced by their mapped netlists,
        /// in Verilator, and the extremes plus N/2000 in Icarus Verilog, a second opinion
        /// on a sample (with cell models from the Liberty functions, it takes seconds a
        /// vector on a default-config netlist).
        /// Exits non-zero on any mismatch.
        #[arg(long, value_name = "N")]
        gate_level: Option<u64>,
        /// Write the committed report instead of printing: FILE.md, FILE-blocks.svg (GE
        /// per block) and FILE-width.svg (the width series), with no timings, so the same
        /// config gives byte-identical files. Implies --gate-level 20000 unless given.
        #[arg(long, value_name = "FILE.md")]
        report: Option<PathBuf>,
        /// Vector widths of the report's width series (14 is configs/texel8.toml's).
        #[arg(long, value_delimiter = ',', default_value = "8,10,12,14,16")]
        series: Vec<i64>,
        /// Also synthesize each unit whole and flattened (ABC across block boundaries) and
        /// compare its ABC `stime` critical path with the stitched per-block timing; exits
        /// non-zero when they differ by more than 10%. Takes a minute or more per unit.
        #[arg(long)]
        flat_check: bool,
        /// Energy per fragment: run N fragments through each unit's gate-level netlist
        /// (Icarus, one a clock), count every net's edges, and price them with the
        /// library's pin capacitances, internal_power tables and leakage. Reported at the
        /// clock target, or at OpenSTA's stage delay when there is none.
        #[arg(long, value_name = "N")]
        power: Option<u64>,
        /// The fragments for --power: N consecutive fragments of a scene file around the middle of its raster (a scan line through its centre; cycled when the scene has fewer).
        #[arg(long, value_name = "SCENE", requires = "power")]
        scene: Option<PathBuf>,
    },
    /// Formally prove a block's mapped netlist equal to its RTL.
    ///
    /// Synthesizes the block to the cell library, which also writes the generic netlist
    /// it hands ABC (Yosys's `synth -flatten -noabc` of the RTL) as an AIG; writes the
    /// mapped netlist as another, and lets ABC's `cec` decide the two. A block with register stages is a Yosys miter of the two, unrolled past the
    /// unit's latency, its last frame proved by ABC's `iprove`. Prints Proved, Differs or
    /// Undecided (the time limit ran out). `--all` proves every distinct block of every
    /// unit and prints a table; every block of the shipped default proves in seconds to
    /// about a minute each.
    Equiv {
        /// Width config: a TOML file, or a built-in (default, wide, minimal, pipelined,
        /// texel8).
        #[arg(long, short)]
        config: PathBuf,
        #[arg(long, short, default_value = "proposed")]
        unit: Unit,
        /// Block kind: normal_mux, normalizer, dot, interpolator, ...
        #[arg(long, short, required_unless_present = "all")]
        block: Option<String>,
        /// Prove every distinct block of every unit of the config, and print a table.
        #[arg(long, conflicts_with = "block")]
        all: bool,
        /// Give up after this many seconds (per block).
        #[arg(long, default_value_t = 600)]
        limit: u64,
        /// Blocks proved at once with --all (each proof is two Yosys runs and one ABC
        /// process; the largest blocks go first).
        #[arg(long, short, default_value_t = 2)]
        jobs: usize,
        /// With --all, prove only shard i of n (`i/n`, 0 ≤ i < n, as in `sweep`): the
        /// distinct blocks in table order, every nth from the ith. The n shards together
        /// prove every block, so n machines (or n runs) can split a config's proofs.
        #[arg(long, conflicts_with = "block")]
        shard: Option<explore::equiv::Shard>,
        /// Prove every block again, whatever the cache holds. Without it, a block whose
        /// RTL, netlist, tools and scripts equal those of a proof decided before takes that
        /// verdict from the cache (`BUMPMUX_CACHE_DIR`), and the table marks it cached.
        #[arg(long)]
        fresh: bool,
        #[arg(long, default_value = "out/equiv")]
        work: PathBuf,
    },
    /// Measure fragments per second of the model's readings against an f32 shader.
    ///
    /// All readings run on the same random fragments, interleaved round by round in one
    /// process; figures are medians and ratios against the f32 glam shader.
    Bench {
        /// Width config: a TOML file, or a built-in (default, wide, minimal, pipelined,
        /// texel8).
        #[arg(long, short, default_value = "default")]
        config: PathBuf,
        #[arg(long, short, default_value = "proposed")]
        unit: Unit,
        /// Fragments per round.
        #[arg(long, default_value_t = 20_000)]
        fragments: usize,
        #[arg(long, default_value_t = 7)]
        rounds: usize,
        /// Also time Verilator and Icarus on this many vectors (run phase; build reported).
        #[arg(long)]
        sims: Option<u64>,
        /// The speed-versus-fidelity table on a scene's fragments instead: every reading
        /// (f32, f64, model, compiled reading, and with --sims N Verilator and Icarus on the
        /// first N fragments) with its error against the bit-true result.
        #[arg(long)]
        scene: Option<PathBuf>,
    },
    /// Differential soak: random valid configs through model, compiled netlist reading and simulators.
    ///
    /// Config k is drawn from its own random stream of --seed, written as TOML text and
    /// parsed, so the parser and validator are soaked too. Every unit of every config runs
    /// the extremes plus --vectors random vectors through the bit-true model and the
    /// compiled netlist reading; one unit per config (rotating) runs them in Verilator after a -Wall
    /// lint; every --icarus-every-th config also in Icarus, and every --gate-every-th is
    /// synthesized and its gate-level netlist simulated. Each disagreement prints with the
    /// command that reproduces it, its work directory is kept, and the exit is non-zero.
    Soak {
        /// Number of random configs.
        #[arg(long, default_value_t = 100)]
        configs: u64,
        /// Index of the first config (with --configs 1, reruns one config of a soak).
        #[arg(long, default_value_t = 0)]
        first: u64,
        /// Random vectors per unit, after the extremes set.
        #[arg(long, short = 'n', default_value_t = 2_000)]
        vectors: u64,
        #[arg(long, short, default_value_t = 1)]
        seed: u64,
        /// Configs checked in parallel.
        #[arg(long, short, default_value_t = 2)]
        jobs: usize,
        /// Also run Icarus Verilog on every k-th config (0: never).
        #[arg(long, default_value_t = 10)]
        icarus_every: u64,
        /// Also synthesize every k-th config with Yosys and simulate its gate-level
        /// netlist in Verilator (0: never).
        #[arg(long, default_value_t = 100)]
        gate_every: u64,
        /// Also run at gate level, for the texture filters, specular methods and
        /// normalizer methods the gate-level set misses, the configs (of the soak or the
        /// next 200 of its stream) of least total analytic GE that have them all.
        #[arg(long)]
        gate_cover: bool,
        /// Model against the compiled netlist reading only; no simulator or synthesis.
        #[arg(long)]
        no_sim: bool,
        /// Work directory; a config's directory is kept only when it disagrees.
        #[arg(long, default_value = "out/soak")]
        work: PathBuf,
        /// Keep every config's work directory.
        #[arg(long)]
        keep: bool,
        /// Also write the totals as JSON.
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// Plant a fault in each simulated unit (checks the checker): `expected` flips one
        /// expected output, `rtl` one adder of the Verilog.
        #[arg(
            long,
            hide = true,
            value_name = "KIND",
            num_args = 0..=1,
            default_missing_value = "expected",
            value_parser = ["expected", "rtl"]
        )]
        inject_fault: Option<String>,
    },
    /// Sweep a grid of configs: area, depth, latency, error and throughput per point.
    ///
    /// Each point is the base config with the --vary keys set. For every unit it measures
    /// GE and depth (Yosys; --analytic for the analytic model, much faster), pipeline
    /// latency, error against the f64 reference over the extremes plus --vectors random
    /// vectors (max and mean LSB, % exact), PSNR, max LSB and shading-normal angle on each
    /// --scene, and model throughput as a ratio against the f32 shader on the same
    /// fragments. Writes OUT/points.json, points.csv, and pareto-ge and pareto-depth as SVG
    /// and PNG (mean error against cost with each unit's Pareto front). Each point is cached in
    /// OUT/cache/ by a hash of its config and options, so a rerun resumes.
    ///
    /// --shard i/n runs every n-th point from i and writes OUT/shard-i-of-n.json; run the
    /// n slices anywhere (a Slurm or GNU parallel array) and join them with sweep-merge.
    Sweep {
        /// Base width config (TOML).
        #[arg(long, short)]
        base: PathBuf,
        /// KEY=RANGE[,KEY=RANGE...]; RANGE is a..b, a..b:step or x|y|z. KEY is a dotted
        /// config key (normalizer.lut_bits, dot.format.width, specular.method), an alias
        /// (rsqrt.lut_bits, rsqrt.newton, rsqrt.method, rsqrt.width, dot.width), or
        /// vector.width: the width series' W, which scales the vector formats together
        /// (vector.frac=F is W = F + 2). Switching specular.method brings the keys each
        /// method needs (logexp tables and log format, or none for squaring).
        #[arg(long, required = true)]
        vary: Vec<String>,
        /// Scenes to measure image-level error on (repeatable).
        #[arg(long)]
        scene: Vec<PathBuf>,
        /// Units, comma-separated (default: every unit the base enables).
        #[arg(long, value_delimiter = ',')]
        units: Vec<Unit>,
        /// Random vectors per point and unit, after the extremes set.
        #[arg(long, short = 'n', default_value_t = 20_000)]
        vectors: u64,
        /// Area from the analytic model instead of Yosys (no depth).
        #[arg(long)]
        analytic: bool,
        /// Points measured in parallel.
        #[arg(long, short, default_value_t = 2)]
        jobs: usize,
        /// Run only slice i of n (0-based), for a job array; join with sweep-merge.
        #[arg(long, value_name = "i/n")]
        shard: Option<String>,
        #[arg(long, short, default_value = "out/sweep")]
        out: PathBuf,
    },
    /// Rank the config's nodes by their share of a scene's image error.
    ///
    /// Widens each format alone (width and fraction by --widen bits), each table by 2
    /// address bits and the Newton iteration by one step, re-renders the scene, and
    /// reports how much of the base config's image MSE against the f64 reference each
    /// change removes, with the analytic GE it adds: the width to buy next is the one
    /// with the largest share per GE.
    Attribute {
        #[arg(long, short)]
        config: PathBuf,
        #[arg(long, short)]
        scene: PathBuf,
        /// Units, comma-separated (default: every unit the config enables).
        #[arg(long, value_delimiter = ',')]
        units: Vec<Unit>,
        /// Bits added to a format's width and fraction.
        #[arg(long, default_value_t = 4)]
        widen: i64,
        /// Also write the table as FILE.md and the rows as FILE.json.
        #[arg(long, value_name = "FILE.md")]
        out: Option<PathBuf>,
    },
    /// Derive the smallest config that a set of scenes needs.
    ///
    /// The scenes decide the unit and features: proposed if any bump-maps (else phong),
    /// specular and its largest exponent, the declared filter (the measured LOD range is
    /// noted). The scenes' fragments are run through the unit's netlist to measure every
    /// node's value range. Then every width of --base is narrowed a bit at a time, largest
    /// GE saving first (width and fraction together, and integer bits the measured range
    /// never uses), while every frame of every scene stays within --max-lsb of the f64
    /// reference (and above --min-psnr). The same narrowing also starts from --base with the
    /// other normalizer method, the other specular method, and both; from the smallest,
    /// each narrowed knob steps back one bit while the rest re-narrow, and the smallest
    /// config found is kept. The result is re-rendered and its RTL run in Verilator on the
    /// scenes' fragments; the written config comments each choice and states the GE saved
    /// against configs/default.toml.
    Fit {
        /// Scenes (repeatable).
        #[arg(long, short, required = true)]
        scene: Vec<PathBuf>,
        /// The config to narrow from (a file or a built-in); it must already meet the bound.
        #[arg(long, short, default_value = "wide")]
        base: PathBuf,
        /// Largest error against the f64 reference, in output LSBs.
        #[arg(long, default_value_t = 1)]
        max_lsb: u64,
        /// Also keep every scene's PSNR at or above this.
        #[arg(long)]
        min_psnr: Option<f64>,
        /// Colour bits per channel of the display (the LSB of --max-lsb).
        #[arg(long, default_value_t = 8)]
        output_bits: u32,
        /// Scene fragments run through the fitted RTL in Verilator (0: skip).
        #[arg(long, default_value_t = 20_000)]
        rtl_vectors: u64,
        #[arg(long, default_value = "out/fit")]
        work: PathBuf,
        /// Where to write the fitted config.
        #[arg(long, short)]
        out: PathBuf,
        /// Fit this unit rather than the one the scenes imply: `classic` gives Blinn's unit
        /// at the same bound, for a comparison at equal error.
        #[arg(long)]
        unit: Option<Unit>,
        /// Also meet this clock target (ps, the cell library's delay unit): every trial is
        /// pipelined for it, registers inside blocks included, and its registers count in
        /// its GE; a speed-for-accuracy fit.
        #[arg(long, value_name = "PS")]
        clock_ps: Option<u32>,
        /// Also write the result (GE, saving, error, measured ranges) as JSON.
        #[arg(long, value_name = "FILE.json")]
        json: Option<PathBuf>,
    },
    /// Join the slices of a sharded sweep into points.json, points.csv and the plots.
    SweepMerge {
        /// shard-*.json files, or directories holding them.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        #[arg(long, short, default_value = "out/sweep")]
        out: PathBuf,
    },
    /// Assemble reports/reliability.md from the corpus, fuzz and soak outputs
    /// (scripts/gen-reports.sh reliability runs them).
    #[command(hide = true)]
    ReliabilityReport {
        #[arg(long)]
        corpus: PathBuf,
        #[arg(long)]
        fuzz: PathBuf,
        #[arg(long)]
        soak: PathBuf,
        #[arg(long, default_value = "reports/reliability.md")]
        out: PathBuf,
    },
    /// Assemble reports/silicon.md from two `area --format json` runs of one config: the
    /// built-in library's and a foundry library's (scripts/gen-reports.sh silicon).
    #[command(hide = true)]
    SiliconReport {
        #[arg(long)]
        built_in: PathBuf,
        #[arg(long)]
        foundry: PathBuf,
        /// The command line that made the page, recorded in it.
        #[arg(long)]
        command: String,
        #[arg(long, default_value = "reports/silicon.md")]
        out: PathBuf,
    },
    /// Assemble reports/tradeoff.md from the sweep, fit, area and bench outputs
    /// (scripts/gen-reports.sh tradeoff runs them).
    #[command(hide = true)]
    TradeoffReport {
        #[arg(long)]
        sweep: PathBuf,
        #[arg(long)]
        fits: PathBuf,
        #[arg(long)]
        area_proposed: Option<PathBuf>,
        #[arg(long)]
        area_classic: Option<PathBuf>,
        #[arg(long)]
        fidelity: PathBuf,
        #[arg(long, default_value = "reports/tradeoff.md")]
        out: PathBuf,
    },
    /// Compare phong, proposed and classic at equal clock: pipeline each unit for one
    /// clock target after another, synthesize it, and report stages, register bits, GE
    /// with the registers, the achieved stage delay and the throughput, with the headline
    /// (classic − phong) / (proposed − phong) at each clock.
    ///
    /// A config with the texture filter in the unit (`texel = "raw"`, the default) has
    /// proposed and classic synthesized again in the paper's architecture (`texel =
    /// "filtered"`) at each clock, and the report gives the headline in both forms: in the
    /// filtered one, proposed − phong held to the normal mux and its own flip-flops.
    ///
    /// The default series runs from unpipelined down to 20% above the fastest clock the
    /// delay model allows in the cell library (its slowest op once adders and multipliers
    /// too slow for a stage are split across stages).
    /// Where OpenSTA finds that target missed after timing closure, targets 10% slower
    /// follow (up to 3) until every unit closes. Each point synthesizes every unit: about a
    /// minute a point at the default config on the built-in library, several on sky130.
    Clocks {
        /// Width config (TOML); its own [pipeline] section is replaced at each point.
        #[arg(long, short)]
        config: PathBuf,
        /// Clock targets in ps, comma-separated; 0 is the unpipelined point.
        #[arg(long, value_delimiter = ',')]
        clocks: Vec<u32>,
        /// Write the report here (markdown) instead of printing it.
        #[arg(long, short)]
        out: Option<PathBuf>,
        /// Work directory for Yosys runs.
        #[arg(long, default_value = "out/clocks")]
        work: PathBuf,
    },
    /// Fit the delay model to the cell library in use (--liberty; the built-in one by
    /// default): every op alone and the chains blocks are made of, synthesized with the area
    /// flow and timed by OpenSTA, plus a flip-flop bank for clock-to-Q and setup. The fit is
    /// saved in the cache under the library's hash, where gen, area, clocks, sweep and fit
    /// find it (they calibrate on first use otherwise), and held to every distinct block of
    /// --configs. Prints the page docs/delay-model.md is made of.
    Calibrate {
        /// Configs whose blocks to hold the fit to (unpipelined); none to skip.
        #[arg(long, value_delimiter = ',', default_value = "default")]
        configs: Vec<PathBuf>,
        /// Write the page here (markdown) instead of printing it.
        #[arg(long, short)]
        out: Option<PathBuf>,
        /// Also write the fit (JSON) here, for --calibration.
        #[arg(long, value_name = "FILE")]
        save: Option<PathBuf>,
        #[arg(long, default_value = "out/calibrate")]
        work: PathBuf,
    },
    /// Validate a config and print the resolved format of every node of each unit.
    CheckConfig {
        /// Width config: a TOML file, or a built-in (default, wide, minimal, pipelined,
        /// texel8).
        config: PathBuf,
        /// List every node instead of grouping repeated ones.
        #[arg(long)]
        all: bool,
    },
}
