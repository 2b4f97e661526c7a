// The image sensor of `crate::noise::image` on the device, after a view's draw: optical blur,
// exposure, vignetting and contrast, photon shot noise, read noise and quantisation, with the
// same counter-based draws (pcg4d of (x, y, key)) and the same single-precision arithmetic as
// the CPU reference (`ImageNoise::apply_into`), line for line.

struct Sensor {
    // Image width and height, pixels.
    size: vec2<u32>,
    // The image's noise key.
    key: vec2<u32>,
    // Blur: 0 none, 1 separable (the taps along rows, then columns), 2 square (a 2-D kernel);
    // taps per kernel row; kernel radius; output words per image row (two samples a word).
    blur: vec4<u32>,
    // Full scale (DN), contrast, exposure, vignetting.
    levels: vec4<f32>,
    // Read noise (DN), full well (electrons; 0: no shot noise), image centre x and y (pixels).
    noise: vec4<f32>,
    // 1 / (squared distance of the corner from the centre), unused.
    extra: vec4<f32>,
    // Radiance values per row of the radiance buffer (rows are padded for the copy), unused.
    rows: vec4<u32>,
};

@group(0) @binding(0) var<uniform> sensor: Sensor;
@group(0) @binding(1) var<storage, read> radiance: array<f32>;
@group(0) @binding(2) var<storage, read> taps: array<f32>;
@group(0) @binding(3) var<storage, read_write> horizontal: array<f32>;
@group(0) @binding(4) var<storage, read_write> samples: array<u32>;

fn pcg4d(v0: vec4<u32>) -> vec4<u32> {
    var v = v0 * 1664525u + 1013904223u;
    v.x += v.y * v.w;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v.w += v.y * v.z;
    v ^= v >> vec4<u32>(16u);
    v.x += v.y * v.w;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v.w += v.y * v.z;
    return v;
}

// A uniform in (0, 1) from the top 24 bits.
fn unit(u: u32) -> f32 {
    return (f32(u >> 8u) + 0.5) * (1.0 / 16777216.0);
}

// ln x for positive normal x: x = m 2^e with m in [0.71, 1.41], then the series of
// 2 atanh((m - 1) / (m + 1)) to its seventh power.
fn ln_series(x: f32) -> f32 {
    let bits = bitcast<u32>(x);
    var e = i32((bits >> 23u) & 0xffu) - 127;
    var m = bitcast<f32>((bits & 0x007fffffu) | 0x3f800000u);
    if (m > 1.4142135) {
        m *= 0.5;
        e += 1;
    }
    let t = (m - 1.0) / (m + 1.0);
    let t2 = t * t;
    let series = t * (2.0 + t2 * (2.0 / 3.0 + t2 * (2.0 / 5.0 + t2 * (2.0 / 7.0))));
    return f32(e) * 0.6931472 + series;
}

// cos(2 pi u) for u in [0, 1]: reduced to a quarter turn, then Taylor's series.
fn cos_turns(u: f32) -> f32 {
    var w = abs(u - 0.5);
    var sign = -1.0;
    if (w > 0.25) {
        w = 0.5 - w;
        sign = 1.0;
    }
    let x = 6.2831855 * w;
    let x2 = x * x;
    let c = 1.0 + x2 * (-1.0 / 2.0 + x2 * (1.0 / 24.0 + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40320.0
        + x2 * (-1.0 / 3628800.0 + x2 * (1.0 / 479001600.0))))));
    return sign * c;
}

// sin(2 pi u) for u in [0, 1]: cos(2 pi (u + 3/4)), the argument taken back into [0, 1].
fn sin_turns(u: f32) -> f32 {
    var v = u + 0.75;
    if (v >= 1.0) {
        v = v - 1.0;
    }
    return cos_turns(v);
}

fn gaussian(a: u32, b: u32) -> f32 {
    return sqrt(-2.0 * ln_series(unit(a))) * cos_turns(unit(b));
}

// Two independent normals (both branches of Box-Muller); the first is gaussian's.
fn gaussian_pair(a: u32, b: u32) -> vec2<f32> {
    let r = sqrt(-2.0 * ln_series(unit(a)));
    return vec2<f32>(r * cos_turns(unit(b)), r * sin_turns(unit(b)));
}

// Poisson electrons of mean lambda: by inversion below 32, the normal approximation above.
fn poisson(lambda: f32, a: u32, b: u32) -> f32 {
    if (lambda >= 32.0) {
        return lambda + sqrt(lambda) * gaussian(a, b);
    }
    let u = unit(a);
    var k = 0.0;
    var p = exp(-lambda);
    var cdf = p;
    let last = 12.0 * sqrt(lambda) + lambda + 12.0;
    while (u > cdf && k < last) {
        k += 1.0;
        p *= lambda / k;
        cdf += p;
    }
    return k;
}

fn load(x: i32, y: i32) -> f32 {
    return radiance[u32(y) * sensor.rows.x + u32(x)];
}

// The horizontal pass of a separable blur, clamped at the borders.
@compute @workgroup_size(64, 1, 1)
fn blur_rows(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = sensor.size.x;
    if (id.x >= w || id.y >= sensor.size.y) {
        return;
    }
    let r = i32(sensor.blur.z);
    var acc = 0.0;
    for (var i = 0; i < i32(sensor.blur.y); i++) {
        let x = clamp(i32(id.x) + i - r, 0, i32(w) - 1);
        acc += taps[i] * load(x, i32(id.y));
    }
    horizontal[id.y * w + id.x] = acc;
}

// The light reaching pixel (x, y) after the optics.
fn signal(x: u32, y: u32) -> f32 {
    let w = i32(sensor.size.x);
    let h = i32(sensor.size.y);
    let n = i32(sensor.blur.y);
    let r = i32(sensor.blur.z);
    if (sensor.blur.x == 1u) {
        var acc = 0.0;
        for (var i = 0; i < n; i++) {
            let yy = clamp(i32(y) + i - r, 0, h - 1);
            acc += taps[i] * horizontal[u32(yy) * u32(w) + x];
        }
        return acc;
    }
    if (sensor.blur.x == 2u) {
        var acc = 0.0;
        for (var ky = 0; ky < n; ky++) {
            let yy = clamp(i32(y) + ky - r, 0, h - 1);
            for (var kx = 0; kx < n; kx++) {
                let k = taps[ky * n + kx];
                if (k != 0.0) {
                    acc += k * load(clamp(i32(x) + kx - r, 0, w - 1), yy);
                }
            }
        }
        return acc;
    }
    return load(i32(x), i32(y));
}

// Pixel (x, y)'s exposed signal, DN of full scale, before any noise.
fn exposed(x: u32, y: u32) -> f32 {
    let contrast = sensor.levels.y;
    let exposure = sensor.levels.z;
    let vignetting = sensor.levels.w;
    var v = (0.5 + contrast * (signal(x, y) - 0.5)) * exposure;
    if (vignetting > 0.0) {
        let dx = f32(x) - sensor.noise.z;
        let dy = f32(y) - sensor.noise.w;
        v *= 1.0 - vignetting * (dx * dx + dy * dy) * sensor.extra.x;
    }
    return v;
}

// Pixel (x, y) with shot noise and its read noise, both from its own hash, DN.
fn with_shot_noise(v: f32, x: u32, y: u32) -> f32 {
    let full = sensor.levels.x;
    let read = sensor.noise.x;
    let full_well = sensor.noise.y;
    let u = pcg4d(vec4<u32>(x, y, sensor.key.x, sensor.key.y));
    let electrons = max(v * full_well, 0.0);
    var shot = 0.0;
    if (electrons > 0.0) {
        shot = poisson(electrons, u.x, u.y) / full_well;
    }
    var out = shot * full;
    if (read > 0.0) {
        out += read * gaussian(u.z, u.w);
    }
    return out;
}

// Clamped first, then rounded half up.
fn quantised(v: f32) -> u32 {
    return u32(clamp(v, 0.0, sensor.levels.x) + 0.5);
}

// Two samples a word (the left one in the low half), row by row: pixels 2j and 2j + 1, which
// without shot noise share the hash of (j, y) for their read noise.
@compute @workgroup_size(64, 1, 1)
fn expose(@builtin(global_invocation_id) id: vec3<u32>) {
    let words = sensor.blur.w;
    if (id.x >= words || id.y >= sensor.size.y) {
        return;
    }
    let full = sensor.levels.x;
    let read = sensor.noise.x;
    let x = 2u * id.x;
    let pair = x + 1u < sensor.size.x;
    var v0 = exposed(x, id.y);
    var v1 = 0.0;
    if (pair) {
        v1 = exposed(x + 1u, id.y);
    }
    if (sensor.noise.y > 0.0) {
        v0 = with_shot_noise(v0, x, id.y);
        v1 = with_shot_noise(v1, x + 1u, id.y);
    } else {
        v0 *= full;
        v1 *= full;
        if (read > 0.0) {
            let u = pcg4d(vec4<u32>(id.x, id.y, sensor.key.x, sensor.key.y));
            let n = gaussian_pair(u.z, u.w);
            v0 += read * n.x;
            v1 += read * n.y;
        }
    }
    var word = quantised(v0);
    if (pair) {
        word |= quantised(v1) << 16u;
    }
    samples[id.y * words + id.x] = word;
}
