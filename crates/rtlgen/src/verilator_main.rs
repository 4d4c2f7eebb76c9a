//! The C++ twin of the Verilog testbench, for Verilator: a `main.cpp` that drives the
//! unit's top module through Verilator's C++ API. It keeps the testbench's protocol
//! cycle for cycle (xorshift32 bubbles and idle data, the mid-stream reset with the
//! vectors in flight resent, the drain, the timeout, the `MISMATCH` and `N passed,
//! N failed` lines), so both benches give the same verdict on the same files. What it
//! changes is speed: the vector files are read by a hand-rolled hex decoder instead of
//! `$readmemh`, and the count is a run-time argument, so one build serves every run.
//!
//! Run: `sim +VEC=inputs.hex +EXP=expected.hex +N=<count> [+SEED= +BUBBLE= +RESET_AT= +RESETS= +RESET_GAP=]`.

use crate::naming::{escape, GENERATOR};
use hwmodel::vectors::Layout;
use std::fmt::Write as _;

/// One port: its Verilog name and where its bits sit in a vector line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    pub name: String,
    pub width: u32,
    pub lsb: u32,
}

/// What the harness needs to know about a unit: its top module, its latency, and the
/// port layout of the vector lines.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Harness {
    pub top: String,
    pub latency: u32,
    pub input_bits: u32,
    pub output_bits: u32,
    pub inputs: Vec<Field>,
    pub outputs: Vec<Field>,
}

impl Harness {
    /// The harness for the layout `testbench::emit` gets.
    pub fn new(layout: &Layout, latency: u32, top: &str) -> Harness {
        let fields = |ports: &[hwmodel::vectors::PortLayout]| {
            ports
                .iter()
                .map(|p| Field {
                    name: escape(&p.name),
                    width: p.width,
                    lsb: p.lsb,
                })
                .collect()
        };
        Harness {
            top: top.to_string(),
            latency,
            input_bits: layout.input_bits,
            output_bits: layout.output_bits,
            inputs: fields(&layout.inputs),
            outputs: fields(&layout.outputs),
        }
    }

    /// The harness's `main.cpp`.
    pub fn main_cpp(&self) -> String {
        let mut drive = String::new();
        for f in &self.inputs {
            let m = member(&f.name);
            if f.width <= 64 {
                let _ = writeln!(
                    drive,
                    "    top->{m} = ({})({});",
                    c_type(f.width),
                    extract("c", f.lsb, f.width)
                );
            } else {
                for (i, lsb, w) in wide_words(f) {
                    let _ = writeln!(
                        drive,
                        "    top->{m}[{i}] = (uint32_t)({});",
                        extract("c", lsb, w)
                    );
                }
            }
        }
        let mut sample = String::new();
        for f in &self.outputs {
            let m = member(&f.name);
            if f.width <= 64 {
                insert(&mut sample, &format!("top->{m}"), f.lsb, f.width);
            } else {
                for (i, lsb, w) in wide_words(f) {
                    insert(&mut sample, &format!("top->{m}[{i}]"), lsb, w);
                }
            }
        }
        TEMPLATE
            .replace("@GENERATOR@", GENERATOR)
            .replace("@TOP@", &self.top)
            .replace("@IW@", &self.input_bits.to_string())
            .replace("@OW@", &self.output_bits.to_string())
            .replace("@LAT@", &self.latency.to_string())
            .replace("@DRIVE@", drive.trim_end())
            .replace("@SAMPLE@", sample.trim_end())
    }
}

/// The harness for `layout` (the same arguments as `testbench::emit`), as `main.cpp` text.
pub fn emit(layout: &Layout, latency: u32, top: &str) -> String {
    Harness::new(layout, latency, top).main_cpp()
}

/// The C++ type Verilator gives a port of this width (up to 64 bits).
fn c_type(width: u32) -> &'static str {
    match width {
        0..=8 => "CData",
        9..=16 => "SData",
        17..=32 => "IData",
        _ => "QData",
    }
}

/// The 32-bit words of a port wider than 64 bits (Verilator's `VlWide`): (index, lsb in
/// the line, width).
fn wide_words(f: &Field) -> impl Iterator<Item = (u32, u32, u32)> + '_ {
    (0..f.width.div_ceil(32)).map(move |i| (i, f.lsb + 32 * i, (f.width - 32 * i).min(32)))
}

/// A `uint64_t` expression for bits `[lsb, lsb + width)` of the word array `v` (bit 0 is
/// bit 0 of `v[0]`), width at most 64; only the words the field touches are read.
fn extract(v: &str, lsb: u32, width: u32) -> String {
    debug_assert!((1..=64).contains(&width));
    let (first, last, s) = (lsb / 32, (lsb + width - 1) / 32, lsb % 32);
    let mut terms = Vec::new();
    for k in first..=last {
        let t = format!("(uint64_t){v}[{k}]");
        terms.push(if k == first {
            if s == 0 {
                t
            } else {
                format!("({t} >> {s})")
            }
        } else {
            format!("({t} << {})", 32 * (k - first) - s)
        });
    }
    let e = terms.join(" | ");
    if width == 64 {
        e
    } else {
        format!("({e}) & {:#x}ULL", (1u64 << width) - 1)
    }
}

/// Statements that OR the value `x` (width bits, at most 64) into the word array `g` at
/// bit `lsb`; `g` starts zeroed.
fn insert(out: &mut String, x: &str, lsb: u32, width: u32) {
    let (first, last, s) = (lsb / 32, (lsb + width - 1) / 32, lsb % 32);
    let mask = if width == 64 {
        String::new()
    } else {
        format!(" & {:#x}ULL", (1u64 << width) - 1)
    };
    let _ = writeln!(
        out,
        "    {{\n        const uint64_t x = (uint64_t)({x}){mask};"
    );
    for k in first..=last {
        let part = if k == first {
            format!("x << {s}")
        } else {
            format!("x >> {}", 32 * (k - first) - s)
        };
        let _ = writeln!(out, "        g[{k}] |= (uint32_t)({part});");
    }
    out.push_str("    }\n");
}

/// The C++ member name Verilator gives a port: C++ keywords get `__SYM__` in front, and
/// each `__` becomes `___05F` (Verilator's encoding of the second underscore).
fn member(name: &str) -> String {
    if CXX_KEYWORDS.contains(&name) {
        return format!("__SYM__{name}");
    }
    let mut out = String::new();
    let mut chars = name.chars().peekable();
    while let Some(c) = chars.next() {
        if c == '_' && chars.peek() == Some(&'_') {
            chars.next();
            out.push_str("___05F");
        } else {
            out.push(c);
        }
    }
    out
}

const CXX_KEYWORDS: &[&str] = &[
    "alignas",
    "alignof",
    "and_eq",
    "asm",
    "auto",
    "bitand",
    "bitor",
    "bool",
    "break",
    "catch",
    "char",
    "class",
    "compl",
    "const",
    "const_cast",
    "constexpr",
    "continue",
    "decltype",
    "delete",
    "do",
    "double",
    "dynamic_cast",
    "enum",
    "explicit",
    "export",
    "extern",
    "false",
    "float",
    "friend",
    "goto",
    "inline",
    "int",
    "long",
    "mutable",
    "namespace",
    "new",
    "noexcept",
    "not_eq",
    "nullptr",
    "operator",
    "or_eq",
    "private",
    "protected",
    "public",
    "register",
    "reinterpret_cast",
    "return",
    "short",
    "signed",
    "sizeof",
    "static",
    "static_assert",
    "static_cast",
    "struct",
    "switch",
    "template",
    "this",
    "thread_local",
    "throw",
    "true",
    "try",
    "typedef",
    "typeid",
    "typename",
    "union",
    "unsigned",
    "using",
    "virtual",
    "void",
    "volatile",
    "wchar_t",
    "while",
    "xor_eq",
];

const TEMPLATE: &str = r#"// Generated by @GENERATOR@: the Verilator C++ harness of unit `@TOP@`, the twin of its
// Verilog testbench (same stimulus stream, bubbles, reset and checks).
// Run: sim +VEC=inputs.hex +EXP=expected.hex +N=<count> [+SEED=s +BUBBLE=k +RESET_AT=v +RESETS=r +RESET_GAP=g]
#include "V@TOP@.h"
#include "V@TOP@___024root.h"
#include "verilated.h"

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

static const int IW = @IW@;
static const int OW = @OW@;
static const int LAT = @LAT@;
static const int IWW = (IW + 31) / 32;
static const int OWW = OW > 0 ? (OW + 31) / 32 : 1;
static const int JUNK_WORDS = IWW > 0 ? IWW : 1;

// Whether the clock edge can change anything. Verilator 5 evaluates all input-driven
// logic on every eval(), so the rising edge's eval of a model without clocked logic only
// recomputes what the falling edge's eval left: skipping it saves about 40% of a
// combinational unit's run. A model without clocked logic has an empty
// `__VactTriggered` vector (`VlTriggerVec<0>`); any other layout (another Verilator
// version) counts as clocked, so the edge is always evaluated there.
template <typename T> struct trigger_count { static constexpr long value = -1; };
template <std::size_t N> struct trigger_count<VlTriggerVec<N>> { static constexpr long value = (long)N; };
template <typename R, typename = void> struct has_clocked_logic { static constexpr bool value = true; };
template <typename R>
struct has_clocked_logic<R, decltype((void)std::declval<R&>().__VactTriggered)> {
    static constexpr bool value = trigger_count<decltype(std::declval<R&>().__VactTriggered)>::value != 0;
};
static const bool CLOCKED = has_clocked_logic<V@TOP@___024root>::value;

// Input fields of one vector line (c: words, bit 0 first) onto the top's ports.
static inline void drive(V@TOP@* top, const uint32_t* c) {
    (void)c;
@DRIVE@
}

// The top's output ports into one expected-line's words (g: zeroed first).
static inline void sample(V@TOP@* top, uint32_t* g) {
    std::memset(g, 0, sizeof(uint32_t) * OWW);
@SAMPLE@
}

// Hex digit values; 0xff marks a character that is not one.
static uint8_t hexval[256];

static void die(const std::string& why) {
    std::fprintf(stderr, "error: %s\n", why.c_str());
    std::exit(2);
}

// A whole file, mapped (regular files) or read.
struct Text {
    const char* data = nullptr;
    size_t size = 0;
    void* map = nullptr;
    std::vector<char> copy;
    ~Text() {
        if (map) munmap(map, size);
    }
};

static void slurp(const char* path, Text& t) {
    const int fd = open(path, O_RDONLY);
    if (fd < 0) die(std::string("cannot open `") + path + "`: " + std::strerror(errno));
    struct stat st;
    if (fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
        void* m = mmap(nullptr, (size_t)st.st_size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
        if (m != MAP_FAILED) {
            t.map = m;
            t.data = (const char*)m;
            t.size = (size_t)st.st_size;
            close(fd);
            return;
        }
    }
    char chunk[1 << 16];
    ssize_t got;
    while ((got = read(fd, chunk, sizeof chunk)) > 0) t.copy.insert(t.copy.end(), chunk, chunk + got);
    if (got < 0) die(std::string("cannot read `") + path + "`: " + std::strerror(errno));
    close(fd);
    t.data = t.copy.data();
    t.size = t.copy.size();
}

// A $readmemh file: hex words separated by white space, with // and /* */ comments,
// @address lines and _ separators; n entries of `width` bits, each in `words` words
// (bit 0 first). Decoded by hand: $readmemh's text parsing was most of the run time.
static std::vector<uint32_t> read_hex(const char* path, int64_t n, int width) {
    const int words = width > 0 ? (width + 31) / 32 : 1;
    const int digits = (width + 3) / 4;
    std::vector<uint32_t> out((size_t)n * words, 0);
    Text text;
    slurp(path, text);
    const char* p = text.data;
    const char* const end = p + text.size;
    int64_t addr = 0, filled = 0, line = 1;
    auto where = [&]() { return std::string(path) + " line " + std::to_string(line); };
    auto not_hex = [&](unsigned char c) {
        const std::string shown = c >= 0x21 && c < 0x7f ? std::string(1, (char)c) : "byte " + std::to_string(c);
        die(where() + ": `" + shown + "` is not a hex digit (x and z digits are not supported)");
    };
    auto at = [&](const char* q) { return q < end ? (unsigned char)*q : 0; };
    auto space = [](unsigned char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; };
    while (p < end && addr < n) {
        const unsigned char c = (unsigned char)*p;
        if (c == '\n') {
            ++line;
            ++p;
            continue;
        }
        if (space(c)) {
            ++p;
            continue;
        }
        if (c == '/' && at(p + 1) == '/') {
            while (p < end && *p != '\n') ++p;
            continue;
        }
        if (c == '/' && at(p + 1) == '*') {
            p += 2;
            while (p < end && !(p[0] == '*' && at(p + 1) == '/')) line += *p++ == '\n';
            if (p >= end) die(where() + ": unterminated /* comment");
            p += 2;
            continue;
        }
        if (c != '@' && c != '_' && hexval[c] == 0xff) not_hex(c);
        uint32_t* v = c == '@' ? nullptr : &out[(size_t)addr * words];
        // Fast path: a word of exactly `digits` digits (as bumpmux writes them), decoded
        // eight digits to a 32-bit word from the last (bits 3:0) up, checked as it goes.
        if (v && digits > 0 && end - p > digits && space((unsigned char)p[digits])) {
            const unsigned char* const first = (const unsigned char*)p;
            const unsigned char* u = first + digits;
            unsigned bad = 0;
            int w = 0;
            for (; u - first >= 8; ++w) {
                u -= 8;
                const unsigned h0 = hexval[u[0]], h1 = hexval[u[1]], h2 = hexval[u[2]], h3 = hexval[u[3]];
                const unsigned h4 = hexval[u[4]], h5 = hexval[u[5]], h6 = hexval[u[6]], h7 = hexval[u[7]];
                bad |= h0 | h1 | h2 | h3 | h4 | h5 | h6 | h7;
                v[w] = h0 << 28 | h1 << 24 | h2 << 20 | h3 << 16 | h4 << 12 | h5 << 8 | h6 << 4 | h7;
            }
            uint32_t top = 0;
            for (const unsigned char* r = first; r < u; ++r) {
                bad |= hexval[*r];
                top = top << 4 | hexval[*r];
            }
            if (u > first) v[w] = top;
            if (!(bad & 0xf0)) {
                if (width % 32) v[words - 1] &= (1u << (width % 32)) - 1;
                p += digits;
                if (++addr > filled) filled = addr;
                continue;
            }
            // Not plain digits (an underscore, say): the general path below.
            std::memset(v, 0, sizeof(uint32_t) * words);
        }
        if (c == '@') ++p;
        const char* s = p;
        while (p < end && (hexval[(unsigned char)*p] != 0xff || *p == '_')) ++p;
        if (p < end && !space((unsigned char)*p) && *p != '/') not_hex((unsigned char)*p);
        if (p == s) die(where() + ": `@` without an address");
        if (!v) {
            addr = 0;
            for (const char* q = s; q < p; ++q)
                if (*q != '_') addr = addr * 16 + hexval[(unsigned char)*q];
            continue;
        }
        // Digits beyond the width are dropped, as in a Verilog assignment.
        int bit = 0;
        for (const char* q = p - 1; q >= s && bit < width; --q) {
            if (*q == '_') continue;
            v[bit >> 5] |= (uint32_t)hexval[(unsigned char)*q] << (bit & 31);
            bit += 4;
        }
        if (width % 32) v[words - 1] &= (1u << (width % 32)) - 1;
        if (++addr > filled) filled = addr;
    }
    if (filled < n)
        die(std::string("`") + path + "` holds " + std::to_string(filled) + " vectors, fewer than +N=" + std::to_string(n));
    return out;
}

// Zero-padded hex of `width` bits, as Verilog's %h prints it.
static std::string hex(const uint32_t* v, int width) {
    std::string s;
    for (int d = (width + 3) / 4 - 1; d >= 0; --d) s += "0123456789abcdef"[(v[(d * 4) >> 5] >> ((d * 4) & 31)) & 15];
    return s;
}

static uint32_t xorshift(uint32_t x) {
    uint32_t y = x ^ (x << 13);
    y = y ^ (y >> 17);
    return y ^ (y << 5);
}

int main(int argc, char** argv) {
    for (int i = 0; i < 256; ++i) hexval[i] = 0xff;
    for (int i = 0; i < 10; ++i) hexval['0' + i] = i;
    for (int i = 0; i < 6; ++i) hexval['a' + i] = hexval['A' + i] = 10 + i;

    const std::unique_ptr<VerilatedContext> ctx{new VerilatedContext};
    ctx->commandArgs(argc, argv);
    const char* vec_file = nullptr;
    const char* exp_file = nullptr;
    int64_t n = -1;
    // +BUBBLE=k: a bubble before a vector with probability k/256 (default 32);
    // +RESET_AT=v: the first mid-stream reset once v vectors are out, as a vector
    // enters (default N/2;
    // -1: never); +RESETS=r resets in all (default 1), +RESET_GAP=g vectors apart
    // (default N/8).
    int32_t bubble = 32;
    bool reset_at_given = false, reset_gap_given = false;
    int32_t reset_at = 0, reset_count = 1, reset_gap = 0;
    uint32_t rng = 0;
    for (int i = 1; i < argc; ++i) {
        const char* a = argv[i];
        auto arg = [&](const char* key) -> const char* {
            const size_t k = std::strlen(key);
            return std::strncmp(a, key, k) == 0 ? a + k : nullptr;
        };
        const char* v;
        if ((v = arg("+VEC="))) {
            vec_file = v;
        } else if ((v = arg("+EXP="))) {
            exp_file = v;
        } else if ((v = arg("+N="))) {
            n = std::strtoll(v, nullptr, 10);
        } else if ((v = arg("+BUBBLE="))) {
            bubble = (int32_t)std::strtol(v, nullptr, 10);
        } else if ((v = arg("+RESET_AT="))) {
            reset_at = (int32_t)std::strtol(v, nullptr, 10);
            reset_at_given = true;
        } else if ((v = arg("+RESETS="))) {
            reset_count = (int32_t)std::strtol(v, nullptr, 10);
        } else if ((v = arg("+RESET_GAP="))) {
            reset_gap = (int32_t)std::strtol(v, nullptr, 10);
            reset_gap_given = true;
        } else if ((v = arg("+SEED="))) {
            rng = (uint32_t)std::strtoull(v, nullptr, 10);
        }
    }
    if (!vec_file) die("+VEC=<inputs.hex> is missing");
    if (!exp_file) die("+EXP=<expected.hex> is missing");
    if (n < 0) die("+N=<vector count> is missing");
    if (!reset_at_given) reset_at = (int32_t)(n / 2);
    if (!reset_gap_given) reset_gap = (int32_t)(n / 8);
    if (rng == 0) rng = 0x2545f491u;
    const std::vector<uint32_t> vin = read_hex(vec_file, n, IW);
    const std::vector<uint32_t> vexp = read_hex(exp_file, n, OW);

    const std::unique_ptr<V@TOP@> top{new V@TOP@{ctx.get()}};
    uint32_t cur[JUNK_WORDS] = {0}, junk[JUNK_WORDS], got[OWW];
    bool rst = true, in_valid = false;
    int64_t sent = 0, seen = 0, passed = 0, failed = 0, first_fail = -1, cycle = 0, tail = 0;
    int64_t resets = 0;
    int rphase = 0;
    top->clk = 0;
    top->rst = rst;
    top->in_valid = in_valid;
    drive(top.get(), cur);
    top->eval();
    auto fail = [&](const char* why) {
        ++failed;
        if (first_fail < 0) {
            first_fail = seen;
            const int64_t k = n == 0 ? -1 : (seen < n ? seen : n - 1);
            static const uint32_t zero[JUNK_WORDS] = {0};
            std::printf("MISMATCH vector %lld cycle %lld: %s; inputs %s expected %s got %s\n",
                        (long long)seen, (long long)cycle, why,
                        hex(k < 0 ? zero : &vin[(size_t)k * IWW], IW).c_str(),
                        hex(k < 0 ? zero : &vexp[(size_t)k * OWW], OW).c_str(), hex(got, OW).c_str());
        }
    };
    // One iteration per rising clock edge. The testbench samples the outputs as they stand
    // before the edge, the unit's registers take the inputs set after the previous edge,
    // and the new inputs (the testbench's non-blocking assignments) apply after the edge.
    for (;;) {
        ++cycle;
        rng = xorshift(rng);
        for (int w = 0; w < JUNK_WORDS; ++w) junk[w] = rng;
        const bool out_valid = top->out_valid;
        sample(top.get(), got);
        bool next_rst = rst, next_valid = in_valid;
        const uint32_t* next_cur = nullptr;
        // The testbench's initial block releases reset after the second edge.
        if (cycle == 2) next_rst = false;
        if (!rst) {
            if (out_valid && seen >= n) {
                fail("out_valid after the last vector");
            } else if (out_valid) {
                if (std::memcmp(got, &vexp[(size_t)seen * OWW], sizeof(uint32_t) * OWW) == 0) ++passed;
                else fail("output differs");
                ++seen;
            }
            if (seen == n) {
                // Drain: nothing may come out after the last vector.
                ++tail;
                if (tail > LAT + 8) {
                    std::printf("%lld passed, %lld failed\n", (long long)passed, (long long)failed);
                    break;
                }
            }
            if (resets < reset_count && reset_at >= 0 && seen >= reset_at + resets * reset_gap && LAT > 0 && sent > seen && (in_valid || sent == n)) {
                // A reset in mid-stream, as a vector enters (so one is in flight past the
                // two reset cycles; with none in flight it would test nothing): the
                // vectors in flight are dropped and sent again.
                rphase = 1;
                next_rst = true;
                next_valid = false;
                next_cur = junk;
                sent = seen;
            } else if (sent < n && (rng >> 24) >= (uint32_t)bubble) {
                next_cur = &vin[(size_t)sent * IWW];
                next_valid = true;
                ++sent;
            } else {
                next_cur = junk;
                next_valid = false;
            }
            if (cycle > 2 * n + LAT + 256 + resets * (2 * LAT + 8)) {
                std::printf("TIMEOUT: %lld of %lld outputs seen\n", (long long)seen, (long long)n);
                std::printf("%lld passed, %lld failed\n", (long long)passed, (long long)(n - passed));
                break;
            }
        } else if (rphase == 1) {
            // Two cycles of reset, then the stream resumes.
            rphase = 2;
        } else if (rphase == 2) {
            rphase = 0;
            ++resets;
            next_rst = false;
        }
        if (CLOCKED) {
            top->clk = 1;
            top->eval();
        }
        rst = next_rst;
        in_valid = next_valid;
        top->rst = rst;
        top->in_valid = in_valid;
        if (next_cur) {
            std::memcpy(cur, next_cur, sizeof(uint32_t) * IWW);
            drive(top.get(), cur);
        }
        if (CLOCKED) top->clk = 0;
        top->eval();
    }
    top->final();
    std::fflush(stdout);
    return 0;
}
"#;
