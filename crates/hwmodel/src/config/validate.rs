//! Validation and resolution: every field of a parsed config checked, each problem named
//! with its key and line, and the per-block parameters the datapath reads built.

use super::*;

pub(super) struct Validator<'a> {
    pub(super) text: &'a str,
    pub(super) path: &'a str,
    pub(super) limits: Limits,
}

impl Validator<'_> {
    fn err(&self, key: &str, message: impl Into<String>) -> Error {
        Error::Invalid {
            path: self.path.into(),
            key: key.into(),
            line: key_line(self.text, key),
            message: message.into(),
        }
    }

    /// A table's address bits: at most [`HARD_LUT_BITS`], and past [`MAX_LUT_BITS`] only
    /// with `allow_large`, since the table is built in memory and as a ROM.
    fn lut_bits(&self, key: &str, v: i64, lo: i64, entry_bits: u32) -> Result<u32, Error> {
        let bits = self.int(key, v, lo, HARD_LUT_BITS as i64)?;
        if bits > MAX_LUT_BITS && !self.limits.allow_large {
            let entries = 1u64 << bits;
            let kbit = (entries * entry_bits as u64) as f64 / 1024.0;
            return Err(self.err(
                key,
                format!(
                    "a {bits}-bit table has {entries} entries of {entry_bits} bits ({kbit:.0} kbit of ROM); \
                     tables past {MAX_LUT_BITS} address bits need --allow-large"
                ),
            ));
        }
        Ok(bits)
    }

    fn int(&self, key: &str, v: i64, lo: i64, hi: i64) -> Result<u32, Error> {
        if v < lo || v > hi {
            return Err(self.err(key, format!("{v} is outside {lo}..={hi}")));
        }
        Ok(v as u32)
    }

    fn format(&self, key: &str, spec: &FormatSpec, signed: bool) -> Result<Format, Error> {
        if spec.width < 1 || spec.width > MAX_CONFIG_WIDTH as i64 {
            return Err(self.err(
                &format!("{key}.width"),
                format!(
                    "width {} is outside 1..={MAX_CONFIG_WIDTH} bits",
                    spec.width
                ),
            ));
        }
        if spec.frac < 0 || spec.frac > spec.width {
            return Err(self.err(
                &format!("{key}.frac"),
                format!(
                    "{} fraction bits do not fit a {}-bit width",
                    spec.frac, spec.width
                ),
            ));
        }
        if signed && spec.width < 2 {
            return Err(self.err(
                &format!("{key}.width"),
                "a signed format needs at least 2 bits",
            ));
        }
        Ok(Format::new(signed, spec.width, spec.frac, "config").expect("range checked above"))
    }

    fn quantizer(
        &self,
        d: &Defaults,
        key: &'static str,
        spec: &FormatSpec,
        signed: bool,
    ) -> Result<Quantizer, Error> {
        debug_assert!(knob_of(key).is_some(), "{key} is in KNOBS");
        Ok(Quantizer::new(
            self.format(key, spec, signed)?,
            spec.quant.unwrap_or(d.quant),
            spec.overflow.unwrap_or(d.overflow),
        )
        .keyed(key))
    }

    fn min_int_bits(&self, key: &str, f: Format, need: i32, why: &str) -> Result<(), Error> {
        if f.int_bits() < need {
            return Err(self.err(
                key,
                format!(
                    "{f} has {} integer bits; {why} needs at least {need}",
                    f.int_bits()
                ),
            ));
        }
        Ok(())
    }

    pub(super) fn resolve(&self, cfg: &Config, name: &str) -> Result<Resolved, Error> {
        let d = &cfg.defaults;
        let mut units = Vec::new();
        if cfg.units.phong {
            units.push(Unit::Phong);
        }
        if cfg.units.proposed {
            units.push(Unit::Proposed);
        }
        if cfg.units.classic {
            units.push(Unit::Classic);
        }
        if units.is_empty() {
            return Err(self.err(
                "units",
                "no unit is enabled; set phong, proposed or classic to true",
            ));
        }

        let wb = self.int(
            "interpolator.weight_bits",
            cfg.interpolator.weight_bits,
            1,
            32,
        )?;
        let interp = InterpParams {
            weight: Format::unsigned(wb + 1, wb as i32),
            vertex: self.format("interpolator.vertex", &cfg.interpolator.vertex, true)?,
            out: self.quantizer(d, "interpolator.output", &cfg.interpolator.output, true)?,
        };

        let bb = self.int("texture.blend_bits", cfg.texture.blend_bits, 1, 24)?;
        let texture = TextureParams {
            filter: cfg.features.filter,
            form: cfg.features.texel,
            texel: self.format("texture.texel", &cfg.texture.texel, true)?,
            blend: Format::unsigned(bb, bb as i32),
            filtered: self.quantizer(d, "texture.filtered", &cfg.texture.filtered, true)?,
        };

        let normalizer = self.normalizer(cfg, &interp)?;

        let dot = self.quantizer(d, DOT_FORMAT, &cfg.dot.format, false)?;
        self.min_int_bits(
            "dot.format",
            dot.fmt,
            1,
            "holding a clamped dot product of 1.0",
        )?;
        if let Some(o) = cfg.dot.format.overflow {
            if o != Overflow::Sat {
                return Err(self.err(
                    "dot.format.overflow",
                    format!("{} cannot be chosen here: the dot product's clamp to [0, 1] is SAT by definition", o.name()),
                ));
            }
        }
        let dot = Quantizer {
            overflow: Overflow::Sat,
            ..dot
        };

        let specular = if cfg.features.specular {
            let Some(s) = &cfg.specular else {
                return Err(self.err(
                    "features.specular",
                    "specular is enabled but there is no [specular] section",
                ));
            };
            Some(self.specular(d, s, dot.fmt)?)
        } else {
            None
        };

        let ob = self.int("combine.output_bits", cfg.combine.output_bits, 1, 16)?;
        let combine = CombineParams {
            coef: self.format("combine.coef", &cfg.combine.coef, false)?,
            out: Quantizer::new(Format::unsigned(ob, ob as i32), d.quant, Overflow::Sat),
        };

        let classic = if cfg.units.classic {
            let Some(c) = &cfg.classic else {
                return Err(self.err(
                    "units.classic",
                    "the classic unit is enabled but there is no [classic] section",
                ));
            };
            Some(ClassicParams {
                tangent_vertex: self.format("classic.tangent_vertex", &c.tangent_vertex, true)?,
                tangent: self.quantizer(d, "classic.tangent", &c.tangent, true)?,
                gradient: self.format("classic.gradient", &c.gradient, true)?,
                gradient_filtered: self.quantizer(
                    d,
                    "classic.gradient_filtered",
                    &c.gradient_filtered,
                    true,
                )?,
                cross: self.quantizer(d, "classic.cross", &c.cross, true)?,
                perturbed: self.quantizer(d, "classic.perturbed", &c.perturbed, true)?,
            })
        } else {
            None
        };

        let stages = match cfg.pipeline.stages {
            Some(s) => Some(self.int("pipeline.stages", s, 0, 64)?),
            None => None,
        };
        // From one NAND2 delay up to 10 µs; whether the datapath can meet it is decided
        // when rtlgen places the registers.
        let clock_ps = match cfg.pipeline.clock_ps {
            Some(c) => Some(self.int("pipeline.clock_ps", c, 16, 10_000_000)?),
            None => None,
        };

        let pipelined = stages.is_some_and(|s| s > 0) || clock_ps.is_some();
        let schedule = match (cfg.pipeline.schedule, pipelined) {
            (Some(s), true) => Some(s),
            (None, true) => Some(PipelineSchedule::default()),
            (None, false) => None,
            (Some(s), false) => {
                return Err(self.err(
                    "pipeline.schedule",
                    format!(
                        "schedule = \"{}\" places registers, but this config has none: give \
                         pipeline.clock_ps or pipeline.stages (at least 1) as well",
                        s.name()
                    ),
                ))
            }
        };

        let resolved = Resolved {
            name: name.to_string(),
            units,
            specular,
            interp,
            texture,
            normalizer,
            dot,
            combine,
            classic,
            pipeline_stages: stages,
            pipeline_clock_ps: clock_ps,
            pipeline_schedule: schedule,
        };
        // Build every enabled unit once with the probe: any format the core cannot hold is
        // reported here, before a single vector is evaluated.
        for &unit in &resolved.units {
            let mut p = Probe::new();
            units::shade(&mut p, &resolved, unit);
            if !p.errors.is_empty() {
                return Err(Error::Datapath {
                    path: self.path.into(),
                    unit: unit.name(),
                    errors: p.errors,
                });
            }
        }
        Ok(resolved)
    }

    fn normalizer(&self, cfg: &Config, interp: &InterpParams) -> Result<NormalizerParams, Error> {
        let d = &cfg.defaults;
        let n = &cfg.normalizer;
        let rsqrt = self.quantizer(d, "normalizer.rsqrt", &n.rsqrt, false)?;
        self.min_int_bits(
            "normalizer.rsqrt",
            rsqrt.fmt,
            2,
            "rsqrt of a range-reduced |v|² (up to 2, Newton terms up to 3)",
        )?;
        let out = self.quantizer(d, "normalizer.output", &n.output, true)?;
        self.min_int_bits("normalizer.output", out.fmt, 1, "a normalized component")?;
        let lut_bits = self.lut_bits("normalizer.lut_bits", n.lut_bits, 2, rsqrt.fmt.width())?;
        // The smallest normalizer input is the interpolated vector; its |v|² has 2W bits.
        let sumsq_bits = 2 * interp.out.fmt.width();
        if lut_bits > sumsq_bits {
            return Err(self.err(
                "normalizer.lut_bits",
                format!(
                    "{lut_bits} address bits exceed the {sumsq_bits} bits of |v|² for a {} vector",
                    interp.out.fmt
                ),
            ));
        }
        let newton_steps = self.int("normalizer.newton_steps", n.newton_steps, 0, 4)?;
        let interp_bits = self.int("normalizer.interp_bits", n.interp_bits, 0, 24)?;
        if n.method == RsqrtMethod::Linear {
            if interp_bits == 0 {
                return Err(self.err(
                    "normalizer.interp_bits",
                    "the linear method needs interp_bits >= 1",
                ));
            }
            if lut_bits + interp_bits > sumsq_bits {
                return Err(self.err(
                    "normalizer.interp_bits",
                    format!(
                        "lut_bits + interp_bits = {} exceed the {sumsq_bits} bits of |v|²",
                        lut_bits + interp_bits
                    ),
                ));
            }
            if newton_steps != 0 {
                return Err(self.err(
                    "normalizer.newton_steps",
                    "newton_steps applies to method = \"newton\" only",
                ));
            }
        } else if interp_bits != 0 {
            return Err(self.err(
                "normalizer.interp_bits",
                "interp_bits applies to method = \"linear\" only",
            ));
        }
        let (table, slope) = match n.method {
            RsqrtMethod::Newton => (Arc::new(tables::rsqrt_seed(lut_bits, rsqrt)), None),
            RsqrtMethod::Linear => {
                let (b, s) = tables::rsqrt_linear(lut_bits, rsqrt);
                (Arc::new(b), Some(Arc::new(s)))
            }
        };
        Ok(NormalizerParams {
            method: n.method,
            lut_bits,
            newton_steps,
            interp_bits,
            rsqrt,
            out,
            table,
            slope,
        })
    }

    fn specular(
        &self,
        d: &Defaults,
        s: &SpecularCfg,
        dot: Format,
    ) -> Result<SpecularParams, Error> {
        let max = self.int("specular.max_exponent", s.max_exponent, 1, 1 << 16)?;
        match s.method {
            SpecularMethod::Squaring => {
                if !max.is_power_of_two() {
                    return Err(self.err(
                        "specular.max_exponent",
                        format!("{max} is not a power of two, which repeated squaring needs (use method = \"logexp\")"),
                    ));
                }
                if s.lut_bits != 0 || s.interp_bits != 0 || s.log.is_some() {
                    return Err(self.err(
                        "specular.method",
                        "lut_bits, interp_bits and log apply to method = \"logexp\" only",
                    ));
                }
                let k_max = max.trailing_zeros();
                Ok(SpecularParams {
                    method: s.method,
                    max_exponent: max,
                    exponent: Format::uint_for(k_max as u64),
                    lut_bits: 0,
                    interp_bits: 0,
                    // Repeated squaring requantizes each power to the dot format.
                    log: Quantizer::new(dot, d.quant, Overflow::Sat).keyed(DOT_FORMAT),
                    log_tables: None,
                    exp_tables: None,
                })
            }
            SpecularMethod::Logexp => {
                let lut_bits = self.lut_bits("specular.lut_bits", s.lut_bits, 1, dot.width())?;
                let interp_bits = self.int("specular.interp_bits", s.interp_bits, 0, 24)?;
                // The mantissa below the leading one has width(dot) - 1 bits.
                let mant = dot.width() - 1;
                if lut_bits + interp_bits > mant {
                    return Err(self.err(
                        "specular.lut_bits",
                        format!(
                            "lut_bits + interp_bits = {} exceed the {mant} mantissa bits of the {dot} dot product",
                            lut_bits + interp_bits
                        ),
                    ));
                }
                let Some(log) = &s.log else {
                    return Err(self.err(
                        "specular.log",
                        "method = \"logexp\" needs a log = { width, frac } format",
                    ));
                };
                let log = self.quantizer(d, "specular.log", log, false)?;
                let exponent = Format::uint_for(max as u64);
                // -log2 x reaches width(dot) for the smallest non-zero x.
                let need = crate::fixed::bits_for(dot.width() as u64) as i32;
                self.min_int_bits(
                    "specular.log",
                    log.fmt,
                    need,
                    "-log2 of the smallest dot product",
                )?;
                if log.fmt.frac() < (lut_bits + interp_bits) as i32 {
                    return Err(self.err(
                        "specular.log.frac",
                        format!(
                            "{} fraction bits cannot address the exp2 table: lut_bits + interp_bits = {}",
                            log.fmt.frac(),
                            lut_bits + interp_bits
                        ),
                    ));
                }
                Ok(SpecularParams {
                    method: s.method,
                    max_exponent: max,
                    exponent,
                    lut_bits,
                    interp_bits,
                    log,
                    log_tables: Some(tables::log2_linear(lut_bits, log)),
                    exp_tables: Some(tables::exp2_linear(lut_bits, dot, log.quant)),
                })
            }
        }
    }
}
