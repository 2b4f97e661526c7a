// Offscreen stereo view of a dot board, a chessboard or a ChArUco board and the arm's links.
// Pixel convention of the project: (0, 0) is the centre of the top-left pixel, so a fragment at
// framebuffer position p has project pixel coordinates p - 0.5.

struct View {
    // Projection from camera coordinates (metres) to clip space.
    clip_from_cam: mat4x4<f32>,
    // Rigid transform of board coordinates into this camera.
    cam_from_target: mat4x4<f32>,
    // Homography from project pixel coordinates (u, v, 1) to board coordinates (x, y, w)
    // (columns; the fourth is unused).
    board_from_pixel: mat4x4<f32>,
    // Rigid transform of base coordinates into this camera (for the arm's links).
    cam_from_base: mat4x4<f32>,
    // fx, fy, cx, cy (pixels).
    intrinsics: vec4<f32>,
    // Dots: pitch (m), dot radius (m), marker radius (m), columns. Chessboard: square (m), 0,
    // 0, inner corners per row. ChArUco: square (m), marker (m), marker bits, squares per row.
    board: vec4<f32>,
    // rows (of dots, inner corners or ChArUco squares), plate albedo, ink albedo, link albedo.
    board2: vec4<f32>,
    // Marker dots (ids as floats), up to four; negative = unused.
    markers: vec4<f32>,
    // Half extents of the plate (m), background radiance, unused.
    plate: vec4<f32>,
    // The lens's coefficients in OpenCV's order: plumb_bob and rational_polynomial k1, k2, p1,
    // p2 here and k3, k4, k5, k6 in lens2 (plumb_bob's k4-k6 zero); equidistant k1-k4 here.
    lens: vec4<f32>,
    lens2: vec4<f32>,
    // The lens model (0 none, 1 plumb_bob or rational_polynomial, 2 equidistant), and the
    // squared normalised radius beyond which vertices are not distorted further.
    lens_model: vec4<f32>,
};

@group(0) @binding(0) var<uniform> view: View;

// A ChArUco board's marker codes by id, two to a vec4 (low, high 32 bits each): bit
// row * bits + col is 1 where that cell of the upright marker is black.
struct MarkerCodes {
    codes: array<vec4<u32>, 512>,
};

@group(0) @binding(1) var<uniform> marker_codes: MarkerCodes;

struct BoardOut {
    @builtin(position) position: vec4<f32>,
};

// A camera-frame point moved to where the lens images it: the clip position of the distorted
// pixel at the point's own depth. Beyond the limit radius the point keeps the limit's radial
// scale.
fn distorted(cam: vec4<f32>) -> vec4<f32> {
    if (view.lens_model.x < 0.5 || cam.z < 1e-3) {
        return cam;
    }
    let x = cam.xy / cam.z;
    let r2 = dot(x, x);
    if (r2 <= view.lens_model.y) {
        return vec4<f32>(distort(x) * cam.z, cam.zw);
    }
    let limit = x * sqrt(view.lens_model.y / r2);
    let scale = length(distort(limit)) / length(limit);
    return vec4<f32>(cam.xy * scale, cam.zw);
}

// The lens's distortion of normalised (undistorted) coordinates, as OpenCV's projectPoints
// (and cv2.fisheye's) computes it.
fn distort(x: vec2<f32>) -> vec2<f32> {
    let r2 = dot(x, x);
    if (view.lens_model.x > 1.5) {
        let r = sqrt(r2);
        let theta = atan(r);
        let t2 = theta * theta;
        let k = view.lens;
        let theta_d = theta * (1.0 + t2 * (k.x + t2 * (k.y + t2 * (k.z + t2 * k.w))));
        return x * select(1.0, theta_d / r, r > 1e-8);
    }
    let k = view.lens;
    let k2 = view.lens2;
    let radial = (1.0 + k.x * r2 + k.y * r2 * r2 + k2.x * r2 * r2 * r2)
        / (1.0 + k2.y * r2 + k2.z * r2 * r2 + k2.w * r2 * r2 * r2);
    let xy = x.x * x.y;
    let tangential = vec2<f32>(
        2.0 * k.z * xy + k.w * (r2 + 2.0 * x.x * x.x),
        k.z * (r2 + 2.0 * x.y * x.y) + 2.0 * k.w * xy,
    );
    return x * radial + tangential;
}

// The Jacobian of `distort` (columns: by x, by y).
fn distortion_jacobian(x: vec2<f32>) -> mat2x2<f32> {
    let r2 = dot(x, x);
    if (view.lens_model.x > 1.5) {
        let r = sqrt(r2);
        if (r < 1e-6) {
            return mat2x2<f32>(1.0, 0.0, 0.0, 1.0);
        }
        let theta = atan(r);
        let t2 = theta * theta;
        let k = view.lens;
        let theta_d = theta * (1.0 + t2 * (k.x + t2 * (k.y + t2 * (k.z + t2 * k.w))));
        let d_theta_d = 1.0 + t2 * (3.0 * k.x + t2 * (5.0 * k.y + t2 * (7.0 * k.z + t2 * 9.0 * k.w)));
        let s = theta_d / r;
        // d s / d r, over r (the radial part is x x^T / r times it).
        let ds = (d_theta_d / (1.0 + r2) - s) / r2;
        return mat2x2<f32>(s + ds * x.x * x.x, ds * x.x * x.y, ds * x.x * x.y, s + ds * x.y * x.y);
    }
    let k = view.lens;
    let k2 = view.lens2;
    let n = 1.0 + k.x * r2 + k.y * r2 * r2 + k2.x * r2 * r2 * r2;
    let d = 1.0 + k2.y * r2 + k2.z * r2 * r2 + k2.w * r2 * r2 * r2;
    let dn = k.x + 2.0 * k.y * r2 + 3.0 * k2.x * r2 * r2;
    let dd = k2.y + 2.0 * k2.z * r2 + 3.0 * k2.w * r2 * r2;
    let s = n / d;
    let g = 2.0 * (dn * d - n * dd) / (d * d);
    let p1 = k.z;
    let p2 = k.w;
    return mat2x2<f32>(
        s + g * x.x * x.x + 2.0 * p1 * x.y + 6.0 * p2 * x.x,
        g * x.x * x.y + 2.0 * p1 * x.x + 2.0 * p2 * x.y,
        g * x.x * x.y + 2.0 * p1 * x.x + 2.0 * p2 * x.y,
        s + g * x.y * x.y + 6.0 * p1 * x.y + 2.0 * p2 * x.x,
    );
}

fn inverse2(m: mat2x2<f32>) -> mat2x2<f32> {
    let det = m[0].x * m[1].y - m[1].x * m[0].y;
    return mat2x2<f32>(m[1].y, -m[0].y, -m[1].x, m[0].x) * (1.0 / det);
}

@vertex
fn board_vs(@location(0) corner: vec3<f32>) -> BoardOut {
    var out: BoardOut;
    let cam = view.cam_from_target * vec4<f32>(corner, 1.0);
    out.position = view.clip_from_cam * distorted(cam);
    return out;
}

fn dot_radius(col: i32, row: i32) -> f32 {
    let id = f32(row * i32(view.board.w) + col);
    if (any(view.markers == vec4<f32>(id))) {
        return view.board.z;
    }
    return view.board.y;
}

// The nearest dot to a board point: signed distance (m) to its edge (negative inside) in x,
// unit vector from its centre towards the point in yz.
fn nearest_dot(q: vec2<f32>) -> vec3<f32> {
    let pitch = view.board.x;
    let cols = view.board.w;
    let rows = view.board2.x;
    let origin = -0.5 * vec2<f32>((cols - 1.0) * pitch, (rows - 1.0) * pitch);
    let g = (q - origin) / pitch;
    let c = clamp(round(g.x), 0.0, cols - 1.0);
    let r = clamp(round(g.y), 0.0, rows - 1.0);
    let offset = q - (origin + vec2<f32>(c, r) * pitch);
    let l = length(offset);
    let n = select(vec2<f32>(1.0, 0.0), offset / l, l > 1e-12);
    return vec3<f32>(l - dot_radius(i32(c), i32(r)), n);
}


// Fraction of the pixel footprint {centre + s du + t dv : s, t in [-1/2, 1/2]} inside a region
// whose signed distance is d0 at the centre and changes by a = n.du, b = n.dv per pixel (the
// edge is straight across one pixel to ~1/(8 R) px). Exact along the steeper of the two
// directions, 4 rows across the other: a row at offset t is covered over
// clamp(1/2 - (d0 + t b) / |a|, 0, 1) of its length.
// Written without branches: a CPU adapter such as lavapipe runs every side of a branch for
// every pixel of a block, so early exits would only add work there.
fn footprint_coverage(d0: f32, a: f32, b: f32) -> f32 {
    let steep = max(abs(a), abs(b));
    let across = select(a, b, abs(a) >= abs(b));
    let inv = 1.0 / max(steep, 1e-12);
    let x = 0.5 - d0 * inv;
    let y = across * inv;
    let rows = 0.25 * (clamp(x - 0.375 * y, 0.0, 1.0) + clamp(x - 0.125 * y, 0.0, 1.0)
        + clamp(x + 0.125 * y, 0.0, 1.0) + clamp(x + 0.375 * y, 0.0, 1.0));
    // A footprint of no extent along the normal is inside or outside as a whole.
    return select(rows, select(0.0, 1.0, d0 < 0.0), steep < 1e-12);
}

// The ink of the chessboard's square (i, j) (columns and rows of squares from the board's
// most negative x and y): 1 on a black square of the field ((i + j) even), else 0.
fn chess_ink(i: f32, j: f32) -> f32 {
    let inside = i >= 0.0 && j >= 0.0 && i <= view.board.w && j <= view.board2.x;
    let black = (i32(max(i + j, 0.0)) % 2) == 0;
    return select(0.0, 1.0, inside && black);
}

// Coverage of the footprint (centre q, spanned by du and dv on the board) by the chessboard's
// black squares: the footprint's share beyond the nearest vertical and the nearest horizontal
// square edge (each a straight edge, `footprint_coverage`) weighs the four squares about the
// nearest corner as a separable filter does (exact where one edge crosses the footprint, and
// point-symmetric about a corner, so a corner's image stays where the corner is).
fn chess_coverage(q: vec2<f32>, du: vec2<f32>, dv: vec2<f32>) -> f32 {
    let s = view.board.x;
    let half = 0.5 * s * vec2<f32>(view.board.w + 1.0, view.board2.x + 1.0);
    let g = (q + half) / s;
    let cell = floor(g);
    let f = g - cell;
    let step = select(vec2<f32>(-1.0), vec2<f32>(1.0), f > vec2<f32>(0.5));
    let distance = min(f, vec2<f32>(1.0) - f) * s;
    let cx = footprint_coverage(distance.x, du.x, dv.x);
    let cy = footprint_coverage(distance.y, du.y, dv.y);
    let here = chess_ink(cell.x, cell.y);
    let across_x = chess_ink(cell.x + step.x, cell.y);
    let across_y = chess_ink(cell.x, cell.y + step.y);
    let diagonal = chess_ink(cell.x + step.x, cell.y + step.y);
    return (1.0 - cx) * ((1.0 - cy) * here + cy * across_y)
        + cx * ((1.0 - cy) * across_x + cy * diagonal);
}

// Along one axis of OpenCV's board frame (metres from the board's top-left corner, y down):
// the square holding t, the printed cell within it (0 the margin before the marker, 1 its
// border, 2 to bits + 1 its bits, bits + 2 the border after, bits + 3 the margin after), the
// distance to the nearest cell edge and the step (+-1) to the cell across it.
fn charuco_axis(t: f32) -> vec4<f32> {
    let s = view.board.x;
    let bits = view.board.z;
    let margin = 0.5 * (s - view.board.y);
    let b = view.board.y / (bits + 2.0);
    let square = floor(t / s);
    let within = t - square * s;
    let k = clamp(floor((within - margin) / b), 0.0, bits + 1.0);
    let before = within < margin;
    let after = within >= s - margin;
    let cell = select(select(1.0 + k, bits + 3.0, after), 0.0, before);
    let lo = select(select(margin + k * b, s - margin, after), 0.0, before);
    let hi = select(select(margin + (k + 1.0) * b, s, after), margin, before);
    let to_lo = within - lo;
    let to_hi = hi - within;
    return vec4<f32>(square, cell, min(to_lo, to_hi), select(-1.0, 1.0, to_hi < to_lo));
}

// The (square, cell) one step along an axis from `at` (`charuco_axis`'s x, y and w).
fn charuco_step(at: vec4<f32>) -> vec2<f32> {
    let last = view.board.z + 3.0;
    let next = at.y + at.w;
    return select(
        select(vec2<f32>(at.x, next), vec2<f32>(at.x + 1.0, 0.0), next > last),
        vec2<f32>(at.x - 1.0, last),
        next < 0.0,
    );
}

// The ink of the ChArUco cell at (square, cell) along x and along y: 1 on a black square
// ((i + j) even, the top-left one black) and on a marker's border and black bits, 0 on the
// white margins and off the field.
fn charuco_ink(x: vec2<f32>, y: vec2<f32>) -> f32 {
    let bits = view.board.z;
    let inside = x.x >= 0.0 && y.x >= 0.0 && x.x < view.board.w && y.x < view.board2.x;
    let i = u32(max(x.x, 0.0));
    let j = u32(max(y.x, 0.0));
    let black_square = ((i + j) % 2u) == 0u;
    let margin = min(x.y, y.y) < 0.5 || max(x.y, y.y) > bits + 2.5;
    let border = min(x.y, y.y) < 1.5 || max(x.y, y.y) > bits + 1.5;
    let columns = u32(view.board.w);
    let id = min((j / 2u) * columns + (j % 2u) * (columns / 2u) + i / 2u, 1023u);
    let bit = u32(clamp((y.y - 2.0) * bits + (x.y - 2.0), 0.0, 63.0));
    let word = marker_codes.codes[id / 2u];
    let code = select(word.xy, word.zw, (id % 2u) == 1u);
    let half = select(code.x, code.y, bit >= 32u);
    let value = f32((half >> (bit % 32u)) & 1u);
    let on_white = select(select(value, 1.0, border), 0.0, margin);
    return select(0.0, select(on_white, 1.0, black_square), inside);
}

// Coverage of the footprint (centre q, spanned by du and dv on the board) by the ChArUco
// board's ink: its squares and marker cells form one grid of rectangles, so the footprint's
// share beyond the nearest cell edge along each axis weighs the four cells about the nearest
// cell corner, as `chess_coverage` does with squares. OpenCV's frame is x + W / 2, H / 2 - y;
// the coverage does not depend on the sign of a footprint's rate.
fn charuco_coverage(q: vec2<f32>, du: vec2<f32>, dv: vec2<f32>) -> f32 {
    let half = 0.5 * view.board.x * vec2<f32>(view.board.w, view.board2.x);
    let ax = charuco_axis(q.x + half.x);
    let ay = charuco_axis(half.y - q.y);
    let cx = footprint_coverage(ax.z, du.x, dv.x);
    let cy = footprint_coverage(ay.z, du.y, dv.y);
    let x0 = ax.xy;
    let y0 = ay.xy;
    let x1 = charuco_step(ax);
    let y1 = charuco_step(ay);
    return (1.0 - cx) * ((1.0 - cy) * charuco_ink(x0, y0) + cy * charuco_ink(x0, y1))
        + cx * ((1.0 - cy) * charuco_ink(x1, y0) + cy * charuco_ink(x1, y1));
}

// The board's radiance at a fragment. `distorted` and `pattern` (0 dots, 1 chessboard, 2
// ChArUco) are constants at each entry point below, so the undistorting Newton iteration is
// compiled only into the distorted views' shaders, and each pattern's coverage only into its
// own.
fn board_radiance(position: vec4<f32>, distorted: bool, pattern: u32) -> f32 {
    var u = position.x - 0.5;
    var v = position.y - 0.5;
    // Through a distorted lens: the undistorted pixel (Newton from the distorted one) and the
    // derivative of the undistorted pixel by the distorted one (columns).
    var undistorted_by_pixel = mat2x2<f32>(1.0, 0.0, 0.0, 1.0);
    if (distorted) {
        let f = view.intrinsics.xy;
        let c = view.intrinsics.zw;
        let xd = (vec2<f32>(u, v) - c) / f;
        var x = xd;
        for (var i = 0; i < 6; i++) {
            x = x - inverse2(distortion_jacobian(x)) * (distort(x) - xd);
        }
        // In pixels: diag(f) J^-1 diag(1 / f).
        let j = inverse2(distortion_jacobian(x));
        undistorted_by_pixel = mat2x2<f32>(
            j[0].x, j[0].y * f.y / f.x, j[1].x * f.x / f.y, j[1].y,
        );
        u = f.x * x.x + c.x;
        v = f.y * x.y + c.y;
    }
    // Board point and the Jacobian of the homography there: the mapping is affine across one
    // pixel to far below a pixel's size, so du and dv span the pixel's footprint on the board.
    let p = view.board_from_pixel * vec4<f32>(u, v, 1.0, 0.0);
    let inv_w = 1.0 / p.z;
    let centre = p.xy * inv_w;
    let h0 = view.board_from_pixel[0].xyz;
    let h1 = view.board_from_pixel[1].xyz;
    var du = (h0.xy - centre * h0.z) * inv_w;
    var dv = (h1.xy - centre * h1.z) * inv_w;
    if (distorted) {
        let j = undistorted_by_pixel;
        let du0 = du;
        du = du0 * j[0].x + dv * j[0].y;
        dv = du0 * j[1].x + dv * j[1].y;
    }
    // Signed distances to the plate's sides; their outward normals are +-x and +-y, so the
    // footprint's rates along them are the components of du and dv.
    let ex = abs(centre.x) - view.plate.x;
    let ey = abs(centre.y) - view.plate.y;
    let sx = sign(centre.x);
    let sy = sign(centre.y);
    // Coverage of the footprint by the ink and by the plate, each in closed form; the ink never
    // comes within a pixel of the plate's border.
    var ink_cover: f32;
    if (pattern == 2u) {
        ink_cover = charuco_coverage(centre, du, dv);
    } else if (pattern == 1u) {
        ink_cover = chess_coverage(centre, du, dv);
    } else {
        let nearest = nearest_dot(centre);
        ink_cover = footprint_coverage(nearest.x, dot(nearest.yz, du), dot(nearest.yz, dv));
    }
    // The plate is the intersection of two strips: its coverage is the product of theirs
    // (exact away from the corners, close at them).
    let cover_x = footprint_coverage(ex, sx * du.x, sx * dv.x);
    let cover_y = footprint_coverage(ey, sy * du.y, sy * dv.y);
    let plate_cover = cover_x * cover_y;
    let on_plate = mix(view.board2.y, view.board2.z, ink_cover);
    return mix(view.plate.z, on_plate, plate_cover);
}

@fragment
fn board_fs(in: BoardOut) -> @location(0) vec4<f32> {
    return vec4<f32>(board_radiance(in.position, false, 0u), 0.0, 0.0, 1.0);
}

@fragment
fn board_distorted_fs(in: BoardOut) -> @location(0) vec4<f32> {
    return vec4<f32>(board_radiance(in.position, true, 0u), 0.0, 0.0, 1.0);
}

@fragment
fn chessboard_fs(in: BoardOut) -> @location(0) vec4<f32> {
    return vec4<f32>(board_radiance(in.position, false, 1u), 0.0, 0.0, 1.0);
}

@fragment
fn chessboard_distorted_fs(in: BoardOut) -> @location(0) vec4<f32> {
    return vec4<f32>(board_radiance(in.position, true, 1u), 0.0, 0.0, 1.0);
}

@fragment
fn charuco_fs(in: BoardOut) -> @location(0) vec4<f32> {
    return vec4<f32>(board_radiance(in.position, false, 2u), 0.0, 0.0, 1.0);
}

@fragment
fn charuco_distorted_fs(in: BoardOut) -> @location(0) vec4<f32> {
    return vec4<f32>(board_radiance(in.position, true, 2u), 0.0, 0.0, 1.0);
}

struct LinkOut {
    @builtin(position) position: vec4<f32>,
    @location(0) normal: vec3<f32>,
};

@vertex
fn link_vs(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> LinkOut {
    var out: LinkOut;
    let cam = view.cam_from_base * vec4<f32>(position, 1.0);
    out.position = view.clip_from_cam * distorted(cam);
    out.normal = (view.cam_from_base * vec4<f32>(normal, 0.0)).xyz;
    return out;
}

@fragment
fn link_fs(in: LinkOut) -> @location(0) vec4<f32> {
    // Lambert shading with a light at the camera.
    let shade = 0.25 + 0.75 * abs(normalize(in.normal).z);
    return vec4<f32>(view.board2.w * shade, 0.0, 0.0, 1.0);
}
