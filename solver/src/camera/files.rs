//! Camera files as their tools write them: ROS's calibration YAML (`camera_calibration_parsers`,
//! `ost.yaml`), a ROS 2 `CameraInfo` message as `ros2 topic echo` prints it, and OpenCV's
//! FileStorage in YAML (`%YAML:1.0` or `%YAML 1.2`, `!!opencv-matrix` and `!!opencv-nd-matrix`
//! entries) and XML. Each gives a [`Camera`]: the camera matrix (`camera_matrix` or `k`), the
//! image size (`image_width`/`image_height` or `width`/`height`) and the lens
//! (`distortion_model` with `distortion_coefficients` or `d`; without a model name, OpenCV's
//! convention by count: none for 0, `plumb_bob` for 4 or 5, `rational_polynomial` for 8; a
//! `plumb_bob` or `rational_polynomial` lens of zeros is an ideal pinhole).
//! Every problem names the file, the line and the key.

use std::path::Path;

use serde::Deserialize;

use super::{Camera, Intrinsics, Lens};

/// An unreadable or invalid camera file, with where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}{}{}: {message}", line.map_or(String::new(), |l| format!(":{l}")), key.as_ref().map_or(String::new(), |k| format!(": {k}")))]
pub struct CameraFileError {
    /// The file.
    pub file: String,
    /// 1-based line in the file, where one is to blame.
    pub line: Option<usize>,
    /// The key, where one is to blame.
    pub key: Option<String>,
    /// What is wrong, and what was expected.
    pub message: String,
}

/// Reads a camera file: XML (`.xml`) as OpenCV's FileStorage writes it, anything else as YAML
/// (a ROS calibration file, a ROS 2 `CameraInfo` message or OpenCV's FileStorage YAML).
pub fn read_camera(path: &Path) -> Result<Camera, CameraFileError> {
    let text = std::fs::read_to_string(path).map_err(|e| CameraFileError {
        file: path.display().to_string(),
        line: None,
        key: None,
        message: format!("cannot read: {e}"),
    })?;
    let file = path.display().to_string();
    match path.extension().and_then(|e| e.to_str()) {
        Some(ext) if ext.eq_ignore_ascii_case("xml") => parse_xml(&text, &file),
        _ => parse_yaml(&text, &file),
    }
}

/// What a camera file says, before it is checked: each entry with the line it starts on.
#[derive(Default)]
struct Entries {
    camera_matrix: Option<(Vec<f64>, Shape, usize)>,
    coefficients: Option<(Vec<f64>, Shape, usize)>,
    model: Option<(String, usize)>,
    width: Option<(i64, usize)>,
    height: Option<(i64, usize)>,
    key_names: KeyNames,
}

/// The shape a matrix entry declares: rows and columns, or an nd-matrix's sizes, or none (a
/// plain list).
#[derive(Clone, Debug, Default)]
struct Shape {
    rows: Option<usize>,
    cols: Option<usize>,
    sizes: Option<Vec<usize>>,
}

impl Shape {
    /// The number of elements declared, where one is.
    fn count(&self) -> Option<usize> {
        match (&self.sizes, self.rows, self.cols) {
            (Some(sizes), _, _) => Some(sizes.iter().product()),
            (None, Some(r), Some(c)) => Some(r * c),
            _ => None,
        }
    }
}

/// The spelling of each entry in this file (a ROS message's `k`, a calibration file's
/// `camera_matrix`), for the messages.
struct KeyNames {
    camera_matrix: &'static str,
    coefficients: &'static str,
    width: &'static str,
    height: &'static str,
}

impl Default for KeyNames {
    fn default() -> Self {
        Self {
            camera_matrix: "camera_matrix",
            coefficients: "distortion_coefficients",
            width: "image_width",
            height: "image_height",
        }
    }
}

/// A matrix entry: ROS's `{rows, cols, data}`, OpenCV's `!!opencv-matrix` (`dt` too) or
/// `!!opencv-nd-matrix` (`sizes`).
#[derive(Deserialize)]
struct YamlMatrix {
    rows: Option<usize>,
    cols: Option<usize>,
    sizes: Option<Vec<usize>>,
    data: Vec<f64>,
}

impl YamlMatrix {
    fn split(self) -> (Vec<f64>, Shape) {
        let shape = Shape {
            rows: self.rows,
            cols: self.cols,
            sizes: self.sizes,
        };
        (self.data, shape)
    }
}

/// The keys a camera file may use; the rest (rectification, projection, header, ...) are
/// not the camera's.
#[derive(Deserialize)]
struct YamlCamera {
    camera_matrix: Option<YamlMatrix>,
    /// A CameraInfo message's row-major camera matrix.
    k: Option<Vec<f64>>,
    distortion_coefficients: Option<YamlMatrix>,
    /// A CameraInfo message's coefficients.
    d: Option<Vec<f64>>,
    distortion_model: Option<String>,
    image_width: Option<i64>,
    image_height: Option<i64>,
    width: Option<i64>,
    height: Option<i64>,
}

fn parse_yaml(text: &str, file: &str) -> Result<Camera, CameraFileError> {
    // OpenCV before 5 writes `%YAML:1.0`, a directive YAML parsers refuse; a comment of the same
    // length keeps every line where it was.
    let text = match text.strip_prefix("%YAML:") {
        Some(rest) => format!("#YAML:{rest}"),
        None => text.to_string(),
    };
    // One document: a `ros2 topic echo` message ends with `---`.
    let document = match text.find("\n---\n") {
        Some(end) if text[..end].lines().any(|l| !l.starts_with(['%', '#'])) => &text[..end + 1],
        _ => text.as_str(),
    };
    let parsed: YamlCamera = serde_yaml_ng::from_str(document).map_err(|e| CameraFileError {
        file: file.into(),
        line: e.location().map(|l| l.line()),
        key: None,
        message: e.to_string(),
    })?;
    let line_of = |key: &str| key_line(document, key);
    let mut entries = Entries::default();
    let message = parsed.k.is_some() || parsed.d.is_some();
    if message {
        entries.key_names = KeyNames {
            camera_matrix: "k",
            coefficients: "d",
            width: "width",
            height: "height",
        };
    }
    let names = &entries.key_names;
    let matrix = |m: Option<YamlMatrix>, list: Option<Vec<f64>>, key: &str| {
        let (data, shape) = match (m, list) {
            (Some(m), _) => m.split(),
            (None, Some(list)) => (list, Shape::default()),
            (None, None) => return None,
        };
        Some((data, shape, line_of(key)))
    };
    entries.camera_matrix = matrix(parsed.camera_matrix, parsed.k, names.camera_matrix);
    entries.coefficients = matrix(parsed.distortion_coefficients, parsed.d, names.coefficients);
    entries.model = parsed
        .distortion_model
        .map(|m| (m, line_of("distortion_model")));
    entries.width = parsed
        .image_width
        .or(parsed.width)
        .map(|w| (w, line_of(names.width)));
    entries.height = parsed
        .image_height
        .or(parsed.height)
        .map(|h| (h, line_of(names.height)));
    camera_of(entries, file)
}

/// The 1-based line on which `key:` starts a line (at any indentation), 0 where none does.
fn key_line(text: &str, key: &str) -> usize {
    text.lines()
        .position(|l| {
            l.trim_start()
                .strip_prefix(key)
                .is_some_and(|rest| rest.starts_with(':'))
        })
        .map_or(0, |i| i + 1)
}

fn parse_xml(text: &str, file: &str) -> Result<Camera, CameraFileError> {
    let fail = |line: Option<usize>, key: Option<&str>, message: String| CameraFileError {
        file: file.into(),
        line,
        key: key.map(str::to_string),
        message,
    };
    let doc = roxmltree::Document::parse(text)
        .map_err(|e| fail(Some(e.pos().row as usize), None, e.to_string()))?;
    let root = doc.root_element();
    if root.tag_name().name() != "opencv_storage" {
        return Err(fail(
            Some(doc.text_pos_at(root.range().start).row as usize),
            None,
            format!(
                "root element <{}>; expected <opencv_storage> (OpenCV's FileStorage XML)",
                root.tag_name().name()
            ),
        ));
    }
    let line_of = |node: roxmltree::Node| doc.text_pos_at(node.range().start).row as usize;
    let numbers = |node: roxmltree::Node, key: &str| -> Result<Vec<f64>, CameraFileError> {
        text_of(node)
            .split_whitespace()
            .map(|v| {
                v.parse::<f64>().map_err(|_| {
                    fail(
                        Some(line_of(node)),
                        Some(key),
                        format!("{v:?} is not a number"),
                    )
                })
            })
            .collect()
    };
    let integer = |node: roxmltree::Node, key: &str| -> Result<i64, CameraFileError> {
        text_of(node).parse::<i64>().map_err(|_| {
            fail(
                Some(line_of(node)),
                Some(key),
                format!("{:?} is not an integer", text_of(node)),
            )
        })
    };
    let matrix = |key: &str| -> Result<Option<(Vec<f64>, Shape, usize)>, CameraFileError> {
        let Some(node) = child(root, key) else {
            return Ok(None);
        };
        let Some(data) = child(node, "data") else {
            return Err(fail(
                Some(line_of(node)),
                Some(key),
                "no <data> (an opencv-matrix has <rows>, <cols>, <dt> and <data>)".into(),
            ));
        };
        let dimension = |name: &str| -> Result<Option<usize>, CameraFileError> {
            child(node, name)
                .map(|n| {
                    usize::try_from(integer(n, key)?).map_err(|_| {
                        fail(Some(line_of(n)), Some(key), format!("negative <{name}>"))
                    })
                })
                .transpose()
        };
        let sizes = child(node, "sizes")
            .map(|n| {
                text_of(n)
                    .split_whitespace()
                    .map(|v| v.parse::<usize>())
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(|_| {
                        fail(
                            Some(line_of(n)),
                            Some(key),
                            "<sizes> is not a list of sizes".into(),
                        )
                    })
            })
            .transpose()?;
        let shape = Shape {
            rows: dimension("rows")?,
            cols: dimension("cols")?,
            sizes,
        };
        Ok(Some((numbers(data, key)?, shape, line_of(node))))
    };
    let scalar = |key: &str| -> Result<Option<(i64, usize)>, CameraFileError> {
        child(root, key)
            .map(|n| Ok((integer(n, key)?, line_of(n))))
            .transpose()
    };
    let entries = Entries {
        camera_matrix: matrix("camera_matrix")?,
        coefficients: matrix("distortion_coefficients")?,
        model: child(root, "distortion_model").map(|n| {
            let name = text_of(n);
            (name.trim_matches('"').to_string(), line_of(n))
        }),
        width: scalar("image_width")?,
        height: scalar("image_height")?,
        key_names: KeyNames::default(),
    };
    camera_of(entries, file)
}

/// The first child element of `node` named `name`.
fn child<'a, 'input>(
    node: roxmltree::Node<'a, 'input>,
    name: &str,
) -> Option<roxmltree::Node<'a, 'input>> {
    node.children()
        .find(|c| c.is_element() && c.tag_name().name() == name)
}

/// An element's text, trimmed.
fn text_of(node: roxmltree::Node) -> String {
    node.text().unwrap_or("").trim().to_string()
}

/// Checks what a file says and makes the camera of it.
fn camera_of(entries: Entries, file: &str) -> Result<Camera, CameraFileError> {
    let names = &entries.key_names;
    let fail = |line: usize, key: &str, message: String| CameraFileError {
        file: file.into(),
        line: (line > 0).then_some(line),
        key: Some(key.into()),
        message,
    };
    let missing = |key: &str, what: &str| CameraFileError {
        file: file.into(),
        line: None,
        key: Some(key.into()),
        message: format!("missing: {what}"),
    };
    let (k, shape, k_line) = entries.camera_matrix.ok_or_else(|| {
        missing(
            names.camera_matrix,
            "the camera matrix (3 x 3: fx, 0, cx, 0, fy, cy, 0, 0, 1)",
        )
    })?;
    let declared = (shape.rows, shape.cols);
    if k.len() != 9
        || shape.count().is_some_and(|n| n != 9)
        || !matches!(declared, (None | Some(3), None | Some(3)))
    {
        return Err(fail(
            k_line,
            names.camera_matrix,
            format!(
                "{} numbers{}; expected a 3 x 3 matrix (fx, 0, cx, 0, fy, cy, 0, 0, 1)",
                k.len(),
                match declared {
                    (Some(r), Some(c)) => format!(" as {r} x {c}"),
                    _ => String::new(),
                }
            ),
        ));
    }
    if k.iter().any(|v| !v.is_finite()) {
        return Err(fail(
            k_line,
            names.camera_matrix,
            "a number is not finite".into(),
        ));
    }
    if k[1] != 0.0 || k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0 {
        return Err(fail(
            k_line,
            names.camera_matrix,
            format!(
                "{k:?} is not a camera matrix without skew (fx, 0, cx, 0, fy, cy, 0, 0, 1); \
                 handeye's cameras have no skew"
            ),
        ));
    }
    let size = |value: Option<(i64, usize)>, key: &str| -> Result<u32, CameraFileError> {
        let (v, line) = value.ok_or_else(|| missing(key, "the image size in pixels"))?;
        u32::try_from(v).ok().filter(|&v| v > 0).ok_or_else(|| {
            fail(
                line,
                key,
                format!("{v}; expected a positive number of pixels"),
            )
        })
    };
    let intrinsics = Intrinsics {
        fx_px: k[0],
        fy_px: k[4],
        cx_px: k[2],
        cy_px: k[5],
        width_px: size(entries.width, names.width)?,
        height_px: size(entries.height, names.height)?,
    };
    let (coefficients, d_shape, d_line) =
        entries
            .coefficients
            .unwrap_or((Vec::new(), Shape::default(), 0));
    if d_shape.count().is_some_and(|n| n != coefficients.len()) {
        return Err(fail(
            d_line,
            names.coefficients,
            format!(
                "{} numbers, but the entry declares {}",
                coefficients.len(),
                d_shape.count().unwrap_or(0)
            ),
        ));
    }
    let (model, model_line) = match entries.model {
        Some((model, line)) => (model, line),
        None => {
            let by_count = match coefficients.len() {
                0 => "none",
                4 | 5 => "plumb_bob",
                8 => "rational_polynomial",
                n => {
                    return Err(fail(
                        d_line,
                        names.coefficients,
                        format!(
                            "{n} coefficients and no distortion_model; handeye reads 0, 4 or 5 \
                             (plumb_bob), 8 (rational_polynomial), or 4 with distortion_model: \
                             equidistant (OpenCV's thin-prism and tilt terms are not modelled)"
                        ),
                    ));
                }
            };
            (by_count.to_string(), d_line)
        }
    };
    let lens = Lens::from_coefficients(&model, &coefficients).map_err(|e| {
        let blame_model = !matches!(
            model.as_str(),
            "none" | "plumb_bob" | "rational_polynomial" | "equidistant"
        );
        match blame_model {
            true => fail(model_line, "distortion_model", e.to_string()),
            false => fail(d_line, names.coefficients, e.to_string()),
        }
    })?;
    // A polynomial lens of zeros is no distortion (ROS writes a rectified camera so, and OpenCV
    // reads it so): an ideal pinhole, so that a pair of them is recognised as rectified.
    let lens = match lens {
        Lens::PlumbBob(_) | Lens::RationalPolynomial(_)
            if coefficients.iter().all(|&c| c == 0.0) =>
        {
            Lens::None
        }
        lens => lens,
    };
    let camera = Camera { intrinsics, lens };
    camera
        .validate()
        .map_err(|e| fail(k_line, names.camera_matrix, e.to_string()))?;
    Ok(camera)
}
