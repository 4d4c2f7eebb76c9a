//! Yosys synthesis of emitted modules to a cell library (the built-in `lib/bumpmux_ge.lib`
//! or a user's, see [`crate::liberty`]),
//! one distinct module body at a time, so that block areas are exact and the difference
//! between two units is exactly the blocks that differ.
//!
//! Per module: `synth -flatten -noabc`, written as an AIG (the gold side of a proof), then
//! (1) generic gates through ABC and `stat -tech cmos` for a transistor estimate, and
//! (2) `dfflibmap` + ABC mapping to the library with a script that leaves out `&fraig -x`
//! (it ran for more than ten minutes on a normalizer), `stat -liberty` for cells and area,
//! ABC's `stime` for the critical path, and `ltp -noff` for logic depth.

use crate::liberty::Liberty;
use crate::tools::{self, Tool};
use crate::Error;
use rtlgen::verilog::{Rtl, RtlFile};
use std::path::Path;

/// The ABC mapping script (fast; `&fraig -x` in Yosys's default stalls on wide blocks).
pub const ABC_SCRIPT: &str =
    "strash\ndc2\n&get -n\n&dch -f\n&nf\n&put\ntopo\nstime -p\nprint_stats\n";
/// The same mapping, then buffering of high-fanout nets and gate sizing for speed (and
/// back down for area where no path needs it), for libraries whose delays depend on load
/// (NLDM tables). Without it a foundry netlist has X1 gates driving a hundred pins: one
/// sky130 NOR3 on a default normalizer path took 10.8 ns, and the block 46.6 ns against
/// 24.7 ns with it, for 2.4% more area. Scalar libraries gain nothing from it.
pub const ABC_SCRIPT_SIZED: &str = "strash\ndc2\n&get -n\n&dch -f\n&nf\n&put\nbuffer -p\nupsize\ndnsize\ntopo\nstime -p\nprint_stats\n";

/// The mapping script for `liberty`.
pub fn abc_script(liberty: &Liberty) -> &'static str {
    if liberty.load_dependent() {
        ABC_SCRIPT_SIZED
    } else {
        ABC_SCRIPT
    }
}
/// Generic-gate mapping for the transistor estimate, also without `&fraig -x`.
const ABC_GENERIC: &str = "strash\ndc2\nmap\n";

#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ModuleCost {
    pub module: String,
    pub cells: u64,
    /// Area in NAND2 gate equivalents: `stat -liberty`'s chip area over the library's
    /// 2-input NAND area.
    pub area_ge: f64,
    /// `stat -tech cmos` on generic gates; flip-flops are not counted.
    pub transistors: u64,
    pub flip_flops: u64,
    /// ABC `stime` critical path (ps), from the library's scalar delays.
    pub delay_ps: f64,
    /// `ltp -noff` longest path, in cells.
    pub depth: u64,
    /// The mapped netlist (`write_verilog -noattr`), for gate-level simulation.
    #[serde(skip)]
    pub netlist: MappedNetlist,
    /// The generic netlist ABC was handed (`synth -flatten -noabc` of the RTL), as an AIG
    /// with its port names (registers as latches): the gold side of a proof.
    #[serde(skip)]
    pub generic_aig: Vec<u8>,
}

/// A mapped netlist as Yosys wrote it, with the place of its module's name in its
/// `module NAME(` header found once, when the netlist is read: the area flow, gate-level
/// runs and calibration use one netlist under the names of every module that shares its
/// key, and set that name as a field rather than searching the text at each use.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MappedNetlist {
    text: String,
    /// The byte range of the module's name in `text`.
    name: std::ops::Range<usize>,
}

impl MappedNetlist {
    /// The netlist `text` of module `module`; None when `text` has no `module NAME(`
    /// header at the start of a line, or more than one.
    pub fn new(text: String, module: &str) -> Option<MappedNetlist> {
        let head = format!("module {module}(");
        let at: Vec<usize> = text
            .match_indices(&head)
            .map(|(i, _)| i)
            .filter(|&i| i == 0 || text.as_bytes()[i - 1] == b'\n')
            .collect();
        let [i] = at[..] else { return None };
        let start = i + "module ".len();
        Some(MappedNetlist {
            name: start..start + module.len(),
            text,
        })
    }
    /// The module's name as synthesized.
    pub fn module(&self) -> &str {
        &self.text[self.name.clone()]
    }
    /// The netlist as Yosys wrote it.
    pub fn text(&self) -> &str {
        &self.text
    }
    pub fn is_empty(&self) -> bool {
        self.text.is_empty()
    }
    /// The netlist with its module named `name`.
    pub fn named(&self, name: &str) -> String {
        [
            &self.text[..self.name.start],
            name,
            &self.text[self.name.end..],
        ]
        .concat()
    }
}

fn number_after<'a>(text: &'a str, key: &str) -> Option<&'a str> {
    text.lines()
        .rev()
        .find_map(|l| l.find(key).map(|i| l[i + key.len()..].trim()))
}

/// Synthesize module `top` (with the files it instantiates) in `dir`.
pub fn synthesize(
    files: &[RtlFile],
    top: &str,
    liberty: &Liberty,
    dir: &Path,
) -> Result<ModuleCost, Error> {
    let yosys = tools::find(Tool::Yosys)?;
    std::fs::create_dir_all(dir).map_err(Error::write(dir))?;
    let paths = crate::workdir::write_files(files, dir)?;
    let abc = dir.join("map.abc");
    hwmodel::outfile::write_atomic(&abc, abc_script(liberty).as_bytes())
        .map_err(Error::write(&abc))?;
    let gen = dir.join("generic.abc");
    hwmodel::outfile::write_atomic(&gen, ABC_GENERIC.as_bytes()).map_err(Error::write(&gen))?;
    let lib = std::fs::canonicalize(&liberty.map_path)
        .map_err(Error::read(&liberty.map_path))?
        .display()
        .to_string();
    let names: Vec<String> = paths
        .iter()
        .map(|p| p.file_name().expect("file").to_string_lossy().into_owned())
        .collect();
    // The generic netlist ABC is handed is also written as an AIG with its port names: it
    // is the gold side of a proof of the mapped netlist ([`crate::gates::equivalence`]),
    // made once here rather than by a second `synth` of the same RTL. `-noblackbox`: a
    // block with no port (a bypassed specular power) stays an empty module rather than a
    // black box, so there is a top module to write.
    // `splitnets` before the netlist is written: ABC merges equal bits of a ROM's data
    // word, and Yosys writes that as a vector assigned from itself
    // (`assign {d[8], d[2:1]} = {d[10], d[12], d[7]}`). Verilator 5.006 takes the
    // vector for a combinational loop (UNOPTFLAT) and mis-simulated such a netlist
    // (tests/data/verilator_unoptflat_netlist.toml: 4 of 1,029 vectors wrong, Icarus
    // right); one wire per bit has no loop to take. `-simple-lhs` then writes each
    // alias as its own assignment, since OpenSTA's reader refuses a concatenation there.
    let script = format!(
        "read_liberty -lib {lib}\n\
         read_verilog -noblackbox {files}\n\
         synth -flatten -noabc -top {top}\n\
         design -save rtl\n\
         dffunmap\n\
         aigmap\n\
         write_aiger -zinit -symbols generic.aig\n\
         design -load rtl\n\
         abc -g AND,NAND,OR,NOR,XOR,XNOR,MUX -script generic.abc\n\
         opt_clean\n\
         tee -q -o cmos.txt stat -tech cmos\n\
         design -load rtl\n\
         dfflibmap -liberty {lib}\n\
         abc -liberty {lib} -script map.abc\n\
         opt_clean\n\
         tee -q -o area.txt stat -liberty {lib}\n\
         tee -q -o ltp.txt ltp -noff\n\
         splitnets\n\
         write_verilog -noattr -simple-lhs mapped.v\n",
        files = names.join(" ")
    );
    let ys = dir.join("synth.ys");
    hwmodel::outfile::write_atomic(&ys, script.as_bytes()).map_err(Error::write(&ys))?;
    let key = cache_key(&yosys, &script, &lib, files, top, liberty);
    let store = crate::cache::Store::open("synth", CACHE_ENTRIES);
    // A hit puts Yosys's own output files in `dir`, and the one reading below parses
    // them: a cached result is read exactly as a fresh one.
    let cached = store
        .as_ref()
        .and_then(|s| s.get(&key))
        .is_some_and(|entry| {
            OUTPUTS
                .iter()
                .all(|f| crate::cache::copy_into_place(&entry.join(f), &dir.join(f)).is_ok())
        });
    if !cached {
        tools::run(
            &yosys,
            &["-q", "-l", "yosys.log", "-s", "synth.ys"],
            dir,
            "yosys.out",
        )?;
    }
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap_or_default();
    let generic_aig = std::fs::read(dir.join("generic.aig")).unwrap_or_default();
    let (area, cmos, ltp, log, netlist) = (
        read("area.txt"),
        read("cmos.txt"),
        read("ltp.txt"),
        read("yosys.log"),
        read("mapped.v"),
    );
    let parse = |what: &'static str| Error::YosysOutput {
        module: top.to_string(),
        what,
        log: dir.join("yosys.log").display().to_string(),
    };
    let counted: Option<u64> = number_after(&area, "Number of cells:").and_then(|s| s.parse().ok());
    // A block that passes its input through (x^1 from a specular power with
    // max_exponent = 1) has no port and no cell: Yosys writes no module and no
    // statistics for it.
    let (netlist, cells) = match MappedNetlist::new(netlist, top) {
        Some(n) => (n, counted.ok_or_else(|| parse("a cell count"))?),
        None if counted.unwrap_or(0) == 0 => (
            MappedNetlist::new(format!("module {top}();\nendmodule\n"), top).expect("one header"),
            0,
        ),
        None => return Err(parse("a mapped netlist (mapped.v)")),
    };
    // A module that is only wiring (a nearest-texel filter) maps to no cell, and Yosys
    // then prints no chip area.
    let area_ge: f64 = match number_after(&area, "Chip area for module") {
        Some(s) => {
            s.rsplit(':')
                .next()
                .and_then(|s| s.trim().parse::<f64>().ok())
                .ok_or_else(|| parse("a chip area"))?
                / liberty.nand2_area
        }
        None if cells == 0 => 0.0,
        None => return Err(parse("a chip area")),
    };
    let transistors: u64 = number_after(&cmos, "Estimated number of transistors:")
        .map(|s| s.trim_end_matches('+'))
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let flip_flops: u64 = area
        .lines()
        .filter_map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            match w.as_slice() {
                [name, n] if liberty.flip_flops.iter().any(|f| f == name) => n.parse::<u64>().ok(),
                _ => None,
            }
        })
        .sum();
    let delay_ps: f64 = log
        .lines()
        .rev()
        .find_map(|l| {
            l.find("Delay =").map(|i| {
                l[i + 7..]
                    .split_whitespace()
                    .next()
                    .unwrap_or("")
                    .to_string()
            })
        })
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.0);
    // `ltp -noff` prints "Longest topological path in <module> (length=N):".
    let depth: u64 = ltp
        .lines()
        .find_map(|l| {
            l.find("length=")
                .map(|i| l[i + 7..].trim_end_matches([')', ':']).to_string())
        })
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    Ok(ModuleCost {
        module: top.to_string(),
        cells,
        area_ge,
        transistors,
        flip_flops,
        delay_ps,
        depth,
        netlist,
        generic_aig,
    })
    .inspect(|_| {
        if let (false, Some(store)) = (cached, &store) {
            let _ = store.put(&key, |entry| {
                OUTPUTS
                    .iter()
                    .try_for_each(|f| std::fs::copy(dir.join(f), entry.join(f)).map(|_| ()))
            });
        }
    })
}

/// The files a synthesis leaves that [`synthesize`] reads; a cache entry holds them.
const OUTPUTS: [&str; 6] = [
    "area.txt",
    "cmos.txt",
    "ltp.txt",
    "yosys.log",
    "mapped.v",
    "generic.aig",
];
/// Syntheses kept in the cache (a few kB to a few MB each); the least recently used go.
const CACHE_ENTRIES: usize = 2000;

/// Everything a synthesis's outputs depend on: Yosys itself, the script (less the
/// library's path `lib` as the script names it, which differs between checkouts of one file), both ABC scripts, the
/// library's content, and the sources.
fn cache_key(
    yosys: &tools::Found,
    script: &str,
    lib: &str,
    files: &[RtlFile],
    top: &str,
    liberty: &Liberty,
) -> String {
    let mut h = crate::cache::Fnv128::new();
    h.field(b"bumpmux yosys synthesis 1");
    h.field(yosys.version.as_bytes());
    h.field(yosys.path.as_os_str().as_encoded_bytes());
    h.field(script.replace(lib, "LIB").as_bytes());
    h.field(abc_script(liberty).as_bytes());
    h.field(ABC_GENERIC.as_bytes());
    // The text's hash, and the mapped copy's content-named file (the excluded cells).
    h.field(liberty.hash.as_bytes());
    h.field(
        liberty
            .map_path
            .file_name()
            .unwrap_or_default()
            .as_encoded_bytes(),
    );
    h.field(top.as_bytes());
    for f in files {
        h.field(f.module.as_bytes());
        h.field(f.text.as_bytes());
    }
    h.key()
}

/// The files a module needs: itself and every module it instantiates, transitively.
pub fn closure(rtl: &Rtl, module: &str) -> Vec<RtlFile> {
    rtl.closure(module)
}

/// A block module's structural key (`rtl::BodyKey`): equal keys print equal bodies, so
/// they have equal cost, in whichever unit. Names carry the unit's prefix; keys do not.
pub fn body_key(rtl: &Rtl, module: &str) -> std::sync::Arc<rtlgen::rtl::BodyKey> {
    rtl.module(module)
        .and_then(|m| m.key.clone())
        .expect("every printed module has a key")
}

#[cfg(test)]
mod tests {
    use super::MappedNetlist;

    #[test]
    fn a_mapped_netlist_is_renamed_at_its_header_only() {
        let text = "/* module a( in a comment */\nmodule a(x, y);\n  a_cell u (.A(x), .Y(y));\nendmodule\n";
        let n = MappedNetlist::new(text.to_string(), "a").unwrap();
        assert_eq!(n.module(), "a");
        assert_eq!(
            n.named("blk"),
            "/* module a( in a comment */\nmodule blk(x, y);\n  a_cell u (.A(x), .Y(y));\nendmodule\n"
        );
        assert!(MappedNetlist::new(text.to_string(), "b").is_none());
        let twice = format!("{text}{text}");
        assert!(MappedNetlist::new(twice, "a").is_none());
    }
}
