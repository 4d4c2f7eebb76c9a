phong.v
phong_combine.v
phong_dot.v
phong_interpolator.v
phong_normalizer.v
phong_rom_rsqrt_seed.v
phong_specular_power.v
