// Offscreen stereo view of a dot board and the arm's links.
// Pixel convention of the project: (0, 0) is the centre of the top-left pixel, so a fragment at
// framebuffer position p has project pixel coordinates p - 0.5.

struct View {
    // Projection from camera coordinates (metres) to clip space.
    clip_from_cam: mat4x4<f32>,
    // Rigid transform of board coordinates into this camera.
    cam_from_target: mat4x4<f32>,
    // Rigid transform of camera coordinates into board coordinates.
    target_from_cam: mat4x4<f32>,
    // Rigid transform of base coordinates into this camera (for the arm's links).
    cam_from_base: mat4x4<f32>,
    // f, cx, cy (pixels), background radiance.
    intrinsics: vec4<f32>,
    // pitch (m), dot radius (m), marker radius (m), columns.
    board: vec4<f32>,
    // rows, plate albedo, dot albedo, link albedo.
    board2: vec4<f32>,
    // Marker dots (ids as floats), up to four; negative = unused.
    markers: vec4<f32>,
    // Half extents of the plate (m), unused, unused.
    plate: vec4<f32>,
};

@group(0) @binding(0) var<uniform> view: View;

struct BoardOut {
    @builtin(position) position: vec4<f32>,
};

@vertex
fn board_vs(@location(0) corner: vec3<f32>) -> BoardOut {
    var out: BoardOut;
    let cam = view.cam_from_target * vec4<f32>(corner, 1.0);
    out.position = view.clip_from_cam * cam;
    return out;
}

// Board coordinates (metres, z = 0 plane) hit by the ray through project pixel (u, v).
fn board_point(u: f32, v: f32) -> vec2<f32> {
    let f = view.intrinsics.x;
    let dir = vec3<f32>((u - view.intrinsics.y) / f, (v - view.intrinsics.z) / f, 1.0);
    // The plane z_target = 0 in camera coordinates: origin o, normal n.
    let o = view.cam_from_target[3].xyz;
    let n = view.cam_from_target[2].xyz;
    let t = dot(o, n) / dot(dir, n);
    let hit = view.target_from_cam * vec4<f32>(dir * t, 1.0);
    return hit.xy;
}

fn dot_radius(col: i32, row: i32) -> f32 {
    let id = f32(row * i32(view.board.w) + col);
    if (any(view.markers == vec4<f32>(id))) {
        return view.board.z;
    }
    return view.board.y;
}

// Signed distance (m) from a board point to the nearest dot's edge: negative inside a dot.
fn dot_distance(q: vec2<f32>) -> f32 {
    let pitch = view.board.x;
    let cols = view.board.w;
    let rows = view.board2.x;
    let origin = -0.5 * vec2<f32>((cols - 1.0) * pitch, (rows - 1.0) * pitch);
    let g = (q - origin) / pitch;
    let c = clamp(round(g.x), 0.0, cols - 1.0);
    let r = clamp(round(g.y), 0.0, rows - 1.0);
    let centre = origin + vec2<f32>(c, r) * pitch;
    return length(q - centre) - dot_radius(i32(c), i32(r));
}

// Radiance of one ray's hit: background off the plate, dot or plate albedo on it.
fn radiance(q: vec2<f32>) -> f32 {
    if (abs(q.x) > view.plate.x || abs(q.y) > view.plate.y) {
        return view.intrinsics.w;
    }
    if (dot_distance(q) < 0.0) {
        return view.board2.z;
    }
    return view.board2.y;
}

const SUB: i32 = 8;

@fragment
fn board_fs(in: BoardOut) -> @location(0) vec4<f32> {
    let u = in.position.x - 0.5;
    let v = in.position.y - 0.5;
    let centre = board_point(u, v);
    // The board mapping is affine across one pixel to far below a pixel's size: the screen-space
    // derivatives give the pixel's footprint on the board.
    let du = dpdxFine(centre);
    let dv = dpdyFine(centre);
    let reach = 0.5 * (length(du) + length(dv));
    let d = dot_distance(centre);
    let edge = max(abs(centre.x) - view.plate.x, abs(centre.y) - view.plate.y);
    var value: f32;
    if (abs(d) > reach && abs(edge) > reach) {
        // The whole footprint is on one side of every edge.
        value = radiance(centre);
    } else {
        // Box-filter the pixel: 8 x 8 samples of its footprint.
        var sum = 0.0;
        for (var i = 0; i < SUB; i = i + 1) {
            for (var j = 0; j < SUB; j = j + 1) {
                let su = (f32(i) + 0.5) / f32(SUB) - 0.5;
                let sv = (f32(j) + 0.5) / f32(SUB) - 0.5;
                sum = sum + radiance(centre + du * su + dv * sv);
            }
        }
        value = sum / f32(SUB * SUB);
    }
    return vec4<f32>(value, 0.0, 0.0, 1.0);
}

struct LinkOut {
    @builtin(position) position: vec4<f32>,
    @location(0) normal: vec3<f32>,
};

@vertex
fn link_vs(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> LinkOut {
    var out: LinkOut;
    let cam = view.cam_from_base * vec4<f32>(position, 1.0);
    out.position = view.clip_from_cam * cam;
    out.normal = (view.cam_from_base * vec4<f32>(normal, 0.0)).xyz;
    return out;
}

@fragment
fn link_fs(in: LinkOut) -> @location(0) vec4<f32> {
    // Lambert shading with a light at the camera.
    let shade = 0.25 + 0.75 * abs(normalize(in.normal).z);
    return vec4<f32>(view.board2.w * shade, 0.0, 0.0, 1.0);
}
