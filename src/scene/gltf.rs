//! glTF 2.0 geometry (`.gltf` with `data:` or external buffers, and binary `.glb`; parsed and
//! validated by the `gltf` crate): every mesh primitive of the file's scene, placed by the node
//! hierarchy (matrix or TRS per node), merged into one world-space mesh for a
//! `[[shapes]] type = "gltf"`. Buffer extents, accessor types and index ranges are checked
//! here before anything is read, so a damaged file is an error naming the glTF element
//! (`meshes[3].primitives[0].attributes.POSITION`), never a panic.
//!
//! Materials ([`load_gltf_with_materials`]): each primitive's `pbrMetallicRoughness` becomes a
//! [`MetallicRoughness`] BSDF (glTF's BRDF, Appendix B of the spec) with its factors, its
//! `baseColorTexture` (sRGB, times `baseColorFactor`) and `metallicRoughnessTexture` (linear;
//! B metallic, G roughness, times their factors), read from `TEXCOORD_0` or `TEXCOORD_1`
//! (`texCoord`) through its `KHR_texture_transform`, baked into the vertices (`UvMap`), with
//! the sampler's wrap modes (filters are ignored: lookups are bilinear). glTF's texture coordinates have
//! `(0, 0)` at the image's top-left corner, Strata's at its bottom-left, so `v` is flipped on
//! import (`v' = 1 − v`) and any texture, glTF's or a TOML material's, lands where the file's
//! authoring tool showed it. `COLOR_0` (linear RGB) multiplies the base colour
//! per vertex, interpolated over each triangle. A material's `alphaMode` `MASK` (with its
//! `alphaCutoff`; `BLEND` is read as `MASK` at 0.5, with a warning) is an alpha mask on its
//! meshes ([`crate::geometry::alpha`]): alpha = `baseColorFactor`'s × `baseColorTexture`'s ×
//! `COLOR_0`'s, and where it is below the cutoff rays pass through the surface. A material's `emissiveFactor` (times
//! `KHR_materials_emissive_strength`, times its sRGB `emissiveTexture`) is its emission: the
//! scene loader makes every emitting object an area light, as for a TOML `emission`, one-sided
//! (the front) unless the material is `doubleSided`. Back faces are not culled: every surface
//! is shaded on the side a ray meets it, its normal flipped towards the ray (what the spec asks
//! of a double-sided material; a single-sided one's back faces, which a rasteriser culls, are
//! shaded the same way). A material's `normalTexture` (linear, not sRGB; its `scale`) is a
//! tangent-space normal map ([`crate::material::NormalMap`]): its primitives carry per-vertex
//! tangents, the file's `TANGENT` (with `NORMAL`; the spec ignores it on flat-shaded
//! primitives) or, without one, MikkTSpace's (`bevy_mikktspace`, the spec's default) from the
//! positions, normals and the normal texture's (Strata, `v`-flipped) texture coordinates.
//! `KHR_materials_transmission` (its factor, its linear `transmissionTexture`'s red channel) and
//! `KHR_materials_ior` make the material a [`PbrTransmission`]: the core BRDF mixed with a rough
//! dielectric of that index, tinted by the base colour (refracting as a solid, not thin-walled;
//! docs/gltf.md). Animated `KHR_lights_punctual` nodes take their pose at the frame window's
//! middle ([`load_gltf_lights_at`]); a window may name the one animation that plays.

use std::path::{Path, PathBuf};

use base64::Engine as _;
use glam::{Mat3, Mat4, Quat, Vec2, Vec3, Vec4};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::{Mode, Semantic};
use thiserror::Error;

use super::gltf_animation::{self, Curve, CurveError, NodeCurves, Property, WeightCurve, Window};
use crate::camera::CameraKey;
use crate::geometry::{AlphaMask, AlphaTexture, QuatDecomposition, TimeRange, TriangleMesh};
use crate::material::{
    Bsdf, ImageTexture, Material, MetallicRoughness, MetallicRoughnessTexture, NormalMap, PbrTransmission,
    Texture, Wrap,
};

/// Why a glTF file gives no mesh.
#[derive(Debug, Error)]
pub enum GltfError {
    /// The file (or an external buffer, named) cannot be read.
    #[error("{0}")]
    Open(String),
    /// The `gltf` crate rejects the file: bad JSON or GLB framing, or a failed validation
    /// (its message names the JSON paths).
    #[error("not a valid glTF file: {0}")]
    Parse(String),
    /// A well-formed file Strata cannot use, at the glTF element `at`.
    #[error("{at}: {message}")]
    At { at: String, message: String },
}

pub(super) fn at(at: impl Into<String>, message: impl Into<String>) -> GltfError {
    GltfError::At { at: at.into(), message: message.into() }
}

/// A loaded glTF file's geometry and the external files it read (buffers, images), for the
/// list of files a render depends on; with materials, one per group of triangles.
pub struct GltfMesh {
    pub mesh: TriangleMesh,
    pub files: Vec<PathBuf>,
    /// The materials the file's primitives use (empty unless asked for).
    pub materials: Vec<Material>,
    /// Per triangle of `mesh`, its index into `materials` (empty unless asked for).
    pub triangle_materials: Vec<u32>,
    /// Per material of `materials`, its alpha mask (`alphaMode` `MASK`, or `BLEND` read as
    /// `MASK` at 0.5), if it has one that can hide anything ([`crate::geometry::alpha`]).
    pub alpha_masks: Vec<Option<std::sync::Arc<AlphaMask>>>,
    /// The nodes whose world transform changes over the frame window, each with its own
    /// mesh (in the node's space) and motion keys; `mesh` holds the others (and may then be
    /// empty).
    pub animated: Vec<AnimatedNode>,
    /// The mesh nodes that deform over the frame window (animated morph-target weights, or a
    /// skin whose joints move), each in world space with vertex time steps
    /// ([`super::gltf_deform`]).
    pub deformed: Vec<DeformedNode>,
    /// One line per thing in the file that is read past.
    pub warnings: Vec<String>,
}

/// A mesh node deformed over the frame window ([`super::gltf_deform`]).
pub struct DeformedNode {
    /// Its index in the file's `nodes`.
    pub node: usize,
    /// Its primitives in world space, with vertex (and normal) time steps uniform over the
    /// time range it was loaded for.
    pub mesh: TriangleMesh,
    /// Per triangle of `mesh`, its index into [`GltfMesh::materials`] (empty unless asked for).
    pub triangle_materials: Vec<u32>,
}

/// A mesh node animated over the frame window ([`super::gltf_animation`]).
pub struct AnimatedNode {
    /// Its index in the file's `nodes`.
    pub node: usize,
    /// Its primitives in the node's own space.
    pub mesh: TriangleMesh,
    /// Per triangle of `mesh`, its index into [`GltfMesh::materials`] (empty unless asked for).
    pub triangle_materials: Vec<u32>,
    /// Node-to-world keys at uniform steps over the time range it was loaded for.
    pub keys: Vec<QuatDecomposition>,
}

/// The bytes of every buffer: the GLB's BIN chunk, a `data:` URI (base64) or a file relative
/// to the glTF file; each at least its declared `byteLength`.
fn buffers(doc: &gltf::Gltf, base: &Path, files: &mut Vec<PathBuf>) -> Result<Vec<Vec<u8>>, GltfError> {
    let mut out = Vec::new();
    for b in doc.buffers() {
        let key = format!("buffers[{}]", b.index());
        let data = match b.source() {
            gltf::buffer::Source::Bin => doc
                .blob
                .clone()
                .ok_or_else(|| at(&key, "no uri, and the file has no binary (GLB BIN) chunk"))?,
            gltf::buffer::Source::Uri(uri) => {
                if let Some(rest) = uri.strip_prefix("data:") {
                    let (_, payload) = rest
                        .split_once(";base64,")
                        .ok_or_else(|| at(format!("{key}.uri"), "a data: URI must be base64 (`;base64,`)"))?;
                    base64::engine::general_purpose::STANDARD
                        .decode(payload)
                        .map_err(|e| at(format!("{key}.uri"), format!("bad base64: {e}")))?
                } else if uri.contains("://") {
                    return Err(at(
                        format!("{key}.uri"),
                        format!("{uri}: only data: URIs and relative files are read"),
                    ));
                } else {
                    let file = base.join(percent_decode(uri));
                    let bytes =
                        crate::fsutil::read_input(&file, crate::fsutil::MAX_MESH_BYTES).map_err(|e| {
                            GltfError::Open(format!("{key}.uri: cannot read {}: {e}", file.display()))
                        })?;
                    files.push(file);
                    bytes
                }
            }
        };
        if data.len() < b.length() {
            return Err(at(
                &key,
                format!("byteLength is {} but the data has {} bytes", b.length(), data.len()),
            ));
        }
        out.push(data);
    }
    Ok(out)
}

/// `%XX` escapes of a URI reference decoded (others kept as they are).
fn percent_decode(uri: &str) -> String {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        match (b[i], b.get(i + 1).and_then(|&c| hex(c)), b.get(i + 2).and_then(|&c| hex(c))) {
            (b'%', Some(h), Some(l)) => {
                out.push((h * 16 + l) as u8);
                i += 3;
            }
            (c, _, _) => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Checks that accessor `a` (named `key`) is of `types` and that everything it reads lies
/// inside its buffer views and buffers, with checked arithmetic (the reader's own would wrap
/// or return nothing). A sparse accessor (glTF 2.0 §3.6.2.3; Blender's exporter writes morph
/// targets so) is checked with its indices (strictly increasing and below `count`, as the
/// spec requires; the `gltf` crate's reader would silently drop the others) and values; its
/// base may have no buffer view (then it is zeros, the spec's rule).
pub(super) fn check_accessor(
    a: &gltf::Accessor,
    key: &str,
    dims: Dimensions,
    types: &[DataType],
    buffers: &[Vec<u8>],
) -> Result<(), GltfError> {
    let name = format!("{key} (accessors[{}])", a.index());
    if a.dimensions() != dims || !types.contains(&a.data_type()) {
        return Err(at(
            name,
            format!("is {:?} of {:?}; expected {dims:?} of {types:?}", a.dimensions(), a.data_type()),
        ));
    }
    if a.count() == 0 {
        return Err(at(name, "count is 0"));
    }
    if let Some(sparse) = a.sparse() {
        check_sparse(a, &sparse, &name, buffers)?;
    }
    match a.view() {
        Some(view) => check_view_range(&view, a.offset(), a.count(), a.size(), &name, buffers).map(|_| ()),
        None if a.sparse().is_some() => Ok(()),
        None => Err(at(&name, "has no bufferView and is not sparse (all zeros is not supported)")),
    }
}

/// Checks that `count` elements of `size` bytes from `offset` of `view` (at its `byteStride`,
/// else packed) lie inside the view, and the view inside its buffer; the bytes they span
/// (from the view's first byte, the elements' stride) on success.
fn check_view_range<'b>(
    view: &gltf::buffer::View,
    offset: usize,
    count: usize,
    size: usize,
    name: &str,
    buffers: &'b [Vec<u8>],
) -> Result<(&'b [u8], usize), GltfError> {
    let stride = view.stride().unwrap_or(size);
    if stride < size {
        return Err(at(name, format!("byteStride {stride} is less than the element size {size}")));
    }
    let end = count
        .checked_sub(1)
        .and_then(|c| c.checked_mul(stride))
        .and_then(|n| n.checked_add(offset))
        .and_then(|n| n.checked_add(size));
    if end.is_none_or(|e| e > view.length()) {
        return Err(at(name, format!("runs past the end of bufferViews[{}]", view.index())));
    }
    let buffer = &buffers[view.buffer().index()];
    let view_end = view.offset().checked_add(view.length());
    match view_end {
        Some(e) if e <= buffer.len() => Ok((&buffer[view.offset()..e], stride)),
        _ => Err(at(
            format!("bufferViews[{}]", view.index()),
            format!("runs past the end of buffers[{}]", view.buffer().index()),
        )),
    }
}

/// The sparse part of accessor `a` (named `name`): `1 ≤ count ≤ a.count()`, its indices and
/// values inside their views, the indices strictly increasing and below `a.count()`.
fn check_sparse(
    a: &gltf::Accessor,
    sparse: &gltf::accessor::sparse::Sparse,
    name: &str,
    buffers: &[Vec<u8>],
) -> Result<(), GltfError> {
    let n = sparse.count();
    if n == 0 || n > a.count() {
        return Err(at(
            format!("{name}.sparse.count"),
            format!("is {n}; need 1 to {} (the accessor's count)", a.count()),
        ));
    }
    let values = sparse.values();
    check_view_range(
        &values.view(),
        values.offset(),
        n,
        a.size(),
        &format!("{name}.sparse.values"),
        buffers,
    )?;
    let indices = sparse.indices();
    let size = indices.index_type().size();
    let ikey = format!("{name}.sparse.indices");
    let (bytes, stride) = check_view_range(&indices.view(), indices.offset(), n, size, &ikey, buffers)?;
    let mut previous: Option<u64> = None;
    for i in 0..n {
        let at_byte = indices.offset() + i * stride;
        let b = &bytes[at_byte..at_byte + size];
        let index = match size {
            1 => u64::from(b[0]),
            2 => u64::from(u16::from_le_bytes([b[0], b[1]])),
            _ => u64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        };
        if index >= a.count() as u64 || previous.is_some_and(|p| index <= p) {
            return Err(at(
                ikey,
                format!(
                    "index {i} is {index}: sparse indices must increase strictly and stay below the accessor's count {}",
                    a.count()
                ),
            ));
        }
        previous = Some(index);
    }
    Ok(())
}

/// Parses and validates a `.gltf` or `.glb` file's bytes with the `gltf` crate.
///
/// The `gltf` crate (1.4.1) unwraps, and so panics on, a few things its own validation does not
/// check or checks too late. They are all checked here first, on the unvalidated document, in
/// one place: every primitive's attribute, index and morph-target accessors (its validation
/// reads `POSITION` before checking it exists), an image's `mimeType`/`uri`, and each animation
/// channel's target node and path. Each was found by the loader fuzzer (one flipped bit in a
/// `.glb`); the rest of the importer reads the document through the crate's checked API.
fn parse(bytes: &[u8]) -> Result<gltf::Gltf, GltfError> {
    let unchecked =
        gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| GltfError::Parse(e.to_string()))?;
    let root = unchecked.document.as_json();
    let accessors = root.accessors.len();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let targets = prim.targets.iter().flatten();
            let used = prim.attributes.values().chain(prim.indices.iter()).chain(
                targets.flat_map(|t| t.positions.iter().chain(t.normals.iter()).chain(t.tangents.iter())),
            );
            for index in used {
                if index.value() >= accessors {
                    return Err(at(
                        format!("meshes[{m}].primitives[{p}]"),
                        format!("accessor {} does not exist (the file has {accessors})", index.value()),
                    ));
                }
            }
        }
    }
    // gltf 1.4.1's `Image::source` unwraps a missing `mimeType` of a buffer-view image and a
    // missing `uri` of any other, and its validation lets both through (found by the loader
    // fuzzer on a damaged Blender file).
    for (i, image) in root.images.iter().enumerate() {
        if image.buffer_view.is_some() && image.mime_type.is_none() {
            return Err(at(
                format!("images[{i}].mimeType"),
                "is missing (an image in a bufferView needs one)",
            ));
        }
        if image.buffer_view.is_none() && image.uri.is_none() {
            return Err(at(format!("images[{i}]"), "has neither a uri nor a bufferView"));
        }
    }
    // gltf-json 1.4.1 validates an animation's samplers and each channel's sampler index, but
    // not the channel's target, whose node `Target::node` and path `Target::property` unwrap
    // (found by the loader fuzzer: one flipped bit in "translation").
    let nodes = root.nodes.len();
    for (a, animation) in root.animations.iter().enumerate() {
        for (c, channel) in animation.channels.iter().enumerate() {
            let key = format!("animations[{a}].channels[{c}].target");
            if channel.target.node.value() >= nodes {
                return Err(at(
                    format!("{key}.node"),
                    format!("node {} does not exist (the file has {nodes})", channel.target.node.value()),
                ));
            }
            if !matches!(channel.target.path, gltf::json::validation::Checked::Valid(_)) {
                return Err(at(format!("{key}.path"), "is not translation, rotation, scale or weights"));
            }
        }
    }
    gltf::Gltf::from_slice(bytes).map_err(|e| GltfError::Parse(e.to_string()))
}

/// Reads and parses the glTF file at `path` (at most [`crate::fsutil::MAX_MESH_BYTES`]).
fn read(path: &Path) -> Result<gltf::Gltf, GltfError> {
    let bytes = crate::fsutil::read_input(path, crate::fsutil::MAX_MESH_BYTES)
        .map_err(|e| GltfError::Open(e.to_string()))?;
    parse(&bytes)
}

/// The scene that is read: the file's `scene`, else `scenes[0]`.
fn shown_scene(doc: &gltf::Gltf) -> Result<gltf::Scene<'_>, GltfError> {
    doc.default_scene().or_else(|| doc.scenes().next()).ok_or_else(|| at("scenes", "the file has no scene"))
}

/// Visits the nodes of `scene` depth-first from its roots, in order, each with its world
/// transform (parent · local), until `visit` returns `false`. A path from a root longer than
/// the file's node count is a cycle: an error naming the node.
fn walk_nodes<'a>(
    doc: &'a gltf::Gltf,
    scene: &gltf::Scene<'a>,
    mut visit: impl FnMut(&gltf::Node<'a>, Mat4) -> Result<bool, GltfError>,
) -> Result<(), GltfError> {
    walk_node_paths(doc, scene, |node, world, _| visit(node, world))
}

/// [`walk_nodes`], with each node's path from its root (node indices, root first, the node
/// last).
fn walk_node_paths<'a>(
    doc: &'a gltf::Gltf,
    scene: &gltf::Scene<'a>,
    mut visit: impl FnMut(&gltf::Node<'a>, Mat4, &[usize]) -> Result<bool, GltfError>,
) -> Result<(), GltfError> {
    let node_count = doc.nodes().len();
    // Every visit as (node, the visit of its parent), so each path can be read back.
    let mut visits: Vec<(usize, Option<usize>)> = Vec::new();
    let mut stack: Vec<(gltf::Node, Mat4, usize, Option<usize>)> =
        scene.nodes().map(|n| (n, Mat4::IDENTITY, 0, None)).collect();
    stack.reverse();
    let mut path = Vec::new();
    while let Some((node, parent, depth, parent_visit)) = stack.pop() {
        if depth > node_count {
            return Err(at(format!("nodes[{}]", node.index()), "the node hierarchy has a cycle"));
        }
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        visits.push((node.index(), parent_visit));
        let this = visits.len() - 1;
        path.clear();
        let mut v = Some(this);
        while let Some(i) = v {
            path.push(visits[i].0);
            v = visits[i].1;
        }
        path.reverse();
        if !visit(&node, world, &path)? {
            return Ok(());
        }
        let children: Vec<_> = node.children().collect();
        stack.extend(children.into_iter().rev().map(|c| (c, world, depth + 1, Some(this))));
    }
    Ok(())
}

/// Each node's animation curves (indexed by node; empty for a node nothing animates) and
/// morph-target weight curves, from every animation of the file (all play at once, over the
/// same time) or, with `only`, from that one.
#[allow(clippy::type_complexity)] // (transform curves, weight curves) per node, used once
fn node_curves(
    doc: &gltf::Gltf,
    buffers: &[Vec<u8>],
    only: Option<usize>,
) -> Result<(Vec<NodeCurves>, Vec<Option<WeightCurve>>), GltfError> {
    let mut out = vec![NodeCurves::default(); doc.nodes().len()];
    // Which channel set each node's property, for the message of a second one.
    let mut set_by: Vec<[Option<String>; 3]> = vec![Default::default(); doc.nodes().len()];
    let mut weights: Vec<Option<(WeightCurve, String)>> = vec![None; doc.nodes().len()];
    for anim in doc.animations().filter(|a| only.is_none_or(|i| a.index() == i)) {
        for channel in anim.channels() {
            let ckey = format!("animations[{}].channels[{}]", anim.index(), channel.index());
            let node = channel.target().node();
            let property = match channel.target().property() {
                gltf::animation::Property::Translation => Property::Translation,
                gltf::animation::Property::Rotation => Property::Rotation,
                gltf::animation::Property::Scale => Property::Scale,
                gltf::animation::Property::MorphTargetWeights => {
                    let curve = super::gltf_deform::weight_curve(&channel, &ckey, buffers)?;
                    let slot = &mut weights[node.index()];
                    if let Some((_, first)) = slot {
                        return Err(at(
                            format!("{ckey}.target"),
                            format!("{first} animates the weights of nodes[{}] already", node.index()),
                        ));
                    }
                    *slot = Some((curve, ckey));
                    continue;
                }
            };
            if let gltf::scene::Transform::Matrix { .. } = node.transform() {
                return Err(at(
                    format!("{ckey}.target"),
                    format!(
                        "nodes[{}] has a matrix; an animated node must have translation/rotation/scale",
                        node.index()
                    ),
                ));
            }
            let sampler = channel.sampler();
            let skey = format!("animations[{}].samplers[{}]", anim.index(), sampler.index());
            let (ikey, okey) = (format!("{skey}.input"), format!("{skey}.output"));
            check_accessor(&sampler.input(), &ikey, Dimensions::Scalar, &[DataType::F32], buffers)?;
            let (dims, types): (Dimensions, &[DataType]) = match property {
                Property::Rotation => (
                    Dimensions::Vec4,
                    &[DataType::F32, DataType::I8, DataType::U8, DataType::I16, DataType::U16],
                ),
                _ => (Dimensions::Vec3, &[DataType::F32]),
            };
            check_accessor(&sampler.output(), &okey, dims, types, buffers)?;
            let reader = channel.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
            let times: Vec<f32> = reader.read_inputs().ok_or_else(|| at(&ikey, "cannot be read"))?.collect();
            use gltf::animation::util::ReadOutputs;
            let values: Vec<Vec4> = match reader.read_outputs().ok_or_else(|| at(&okey, "cannot be read"))? {
                ReadOutputs::Translations(v) | ReadOutputs::Scales(v) => {
                    v.map(|[x, y, z]| Vec4::new(x, y, z, 0.0)).collect()
                }
                ReadOutputs::Rotations(r) => r.into_f32().map(Vec4::from).collect(),
                ReadOutputs::MorphTargetWeights(_) => unreachable!("weights channels are skipped"),
            };
            let interpolation = match sampler.interpolation() {
                gltf::animation::Interpolation::Linear => gltf_animation::Interpolation::Linear,
                gltf::animation::Interpolation::Step => gltf_animation::Interpolation::Step,
                gltf::animation::Interpolation::CubicSpline => gltf_animation::Interpolation::CubicSpline,
            };
            let curve = Curve::new(property, interpolation, times, values).map_err(|e| match e {
                CurveError::Input(m) => at(&ikey, m),
                CurveError::Output(m) => at(&okey, m),
            })?;
            let slot = &mut set_by[node.index()][property as usize];
            if let Some(first) = slot {
                return Err(at(
                    format!("{ckey}.target"),
                    format!("{first} animates the same {property:?} of nodes[{}] already", node.index()),
                ));
            }
            *slot = Some(ckey);
            *out[node.index()].slot(property) = Some(curve);
        }
    }
    Ok((out, weights.into_iter().map(|w| w.map(|(c, _)| c)).collect()))
}

/// The index of the animation named `name` (its `name`, or `animations[i]`), or `None` for
/// `None`; an unknown name is an error listing the file's animations.
fn chosen_animation(doc: &gltf::Gltf, name: Option<&str>) -> Result<Option<usize>, GltfError> {
    let Some(name) = name else { return Ok(None) };
    let label =
        |a: &gltf::Animation| a.name().map_or(format!("animations[{}]", a.index()), |n| format!("\"{n}\""));
    if let Some(a) =
        doc.animations().find(|a| a.name() == Some(name) || format!("animations[{}]", a.index()) == name)
    {
        return Ok(Some(a.index()));
    }
    let names: Vec<String> = doc.animations().map(|a| label(&a)).collect();
    Err(at(
        "animations",
        if names.is_empty() {
            format!("no animation \"{name}\": the file has none")
        } else {
            format!("no animation \"{name}\"; the file has {}", names.join(", "))
        },
    ))
}

/// The file's node animation ([`gltf_animation`]): each node's curves, its rest
/// translation/rotation/scale and its fixed matrix, and so any node's world transform at a
/// Strata time. Mesh nodes ([`load_gltf_at`]) and camera nodes ([`load_gltf_camera_at`]) are
/// posed by the same [`NodeAnimation::world_at`].
pub(super) struct NodeAnimation {
    curves: Vec<NodeCurves>,
    rest: Vec<(Vec3, Quat, Vec3)>,
    fixed: Vec<Mat4>,
    /// Each node's morph-target weight curve, if a `weights` channel targets it.
    pub(super) weights: Vec<Option<WeightCurve>>,
}

impl NodeAnimation {
    /// Reads every animation of `doc`, or only the one `window` names ([`chosen_animation`],
    /// [`node_curves`]).
    fn read(doc: &gltf::Gltf, buffers: &[Vec<u8>], window: &Window) -> Result<Self, GltfError> {
        let only = chosen_animation(doc, window.animation.as_deref())?;
        let (curves, weights) = node_curves(doc, buffers, only)?;
        let rest = doc
            .nodes()
            .map(|n| {
                let (t, r, s) = n.transform().decomposed();
                (Vec3::from(t), Quat::from_array(r), Vec3::from(s))
            })
            .collect();
        let fixed = doc.nodes().map(|n| Mat4::from_cols_array_2d(&n.transform().matrix())).collect();
        Ok(NodeAnimation { curves, rest, fixed, weights })
    }

    /// Whether an animation channel targets node `n`.
    fn is_animated(&self, n: usize) -> bool {
        self.curves[n] != NodeCurves::default()
    }

    /// Whether the node at the end of `path` (node indices from its root) moves with an
    /// animation, its own or an ancestor's.
    pub(super) fn moves(&self, path: &[usize]) -> bool {
        path.iter().any(|&n| self.is_animated(n))
    }

    /// The world transform at Strata time `x` of the node at the end of `path`: the product
    /// along the path of each node's local transform, animated or fixed, at the file's time
    /// `window.seconds(x)`.
    pub(super) fn world_at(&self, path: &[usize], window: &Window, x: f32) -> Mat4 {
        let t = window.seconds(x);
        path.iter().fold(Mat4::IDENTITY, |w, &n| {
            w * if self.is_animated(n) { self.curves[n].local(self.rest[n], t) } else { self.fixed[n] }
        })
    }
}

/// Loads the default scene (or the first) of the glTF file at `path`: every primitive of every
/// mesh its nodes place, in world space (normals by the inverse transpose; triangles of a node
/// with a mirroring transform reversed, so the front side stays the front), merged into one
/// mesh. Primitives without normals are flat-shaded (their triangles get their own vertices and
/// face normals); texture coordinates are `TEXCOORD_0` with `v` flipped to Strata's
/// convention (see the module doc; zero on primitives without them).
pub fn load_gltf(path: &Path) -> Result<GltfMesh, GltfError> {
    load_gltf_at(path, false, &Window::DEFAULT, &TimeRange::FULL)
}

/// [`load_gltf`], and each primitive's material (see the module doc; a primitive without one
/// has glTF's default: white, metallic 1, roughness 1).
pub fn load_gltf_with_materials(path: &Path) -> Result<GltfMesh, GltfError> {
    load_gltf_at(path, true, &Window::DEFAULT, &TimeRange::FULL)
}

/// [`load_gltf`] (and, with `with_materials`, [`load_gltf_with_materials`]) posed by the
/// file's animations over the frame window `window`: a mesh node whose world transform
/// changes over Strata's time range `range` (mapped to seconds by `window`) is an
/// [`AnimatedNode`] with motion keys by [`gltf_animation::motion_keys`]'s rule; every other
/// node is baked into `mesh` at its pose at the start of `range`. A file without animations
/// gives exactly what it gave before animations were read.
pub fn load_gltf_at(
    path: &Path,
    with_materials: bool,
    window: &Window,
    range: &TimeRange,
) -> Result<GltfMesh, GltfError> {
    let doc = read(path)?;
    let mut files = Vec::new();
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let buffers = buffers(&doc, &base, &mut files)?;
    let scene = shown_scene(&doc)?;
    // What the file has that is read past or read otherwise than it says, one line each
    // (alpha BLEND read as MASK, an emitting material's alpha mask).
    let mut warnings = Vec::new();
    let animation = NodeAnimation::read(&doc, &buffers, window)?;
    let mut out = Parts { read_colors: with_materials, ..Parts::default() };
    // Each material's texture coordinates (with the file's materials only).
    let uv_maps: Vec<UvMap> = if with_materials {
        doc.materials().map(|m| UvMap::of_material(&m)).collect::<Result<_, _>>()?
    } else {
        Vec::new()
    };
    let uv_map = |p: &gltf::Primitive| {
        p.material().index().and_then(|i| uv_maps.get(i).copied()).unwrap_or(UvMap::PLAIN)
    };
    // Whether a primitive's material has a normal map, so its vertices need tangents.
    let needs_tangents = |p: &gltf::Primitive| with_materials && p.material().normal_texture().is_some();
    // The glTF materials used, in order of first use (`None`: the default material), and
    // each triangle's index into them.
    let mut groups: Vec<Option<usize>> = Vec::new();
    let mut group_of = |gltf_material: Option<usize>| match groups.iter().position(|&g| g == gltf_material) {
        Some(g) => g as u32,
        None => {
            groups.push(gltf_material);
            groups.len() as u32 - 1
        }
    };
    let mut triangle_materials: Vec<u32> = Vec::new();
    let mut animated = Vec::new();
    let mut deformed = Vec::new();
    let deformation = super::gltf_deform::Deformer::new(&doc, &buffers, &animation, window, range)?;
    walk_node_paths(&doc, &scene, |node, world, path| {
        if !world.is_finite() {
            return Err(at(format!("nodes[{}]", node.index()), "the transform is not finite"));
        }
        let Some(mesh) = node.mesh() else { return Ok(true) };
        let mut world = world;
        // The node's primitives in its own space (for a moving or deforming node), each
        // triangle's material group, and each primitive's first vertex and triangle.
        let node_space = |group_of: &mut dyn FnMut(Option<usize>) -> u32| {
            let mut own = Parts { read_colors: with_materials, ..Parts::default() };
            let mut own_materials = Vec::new();
            let mut starts = Vec::new();
            for p in mesh.primitives() {
                let key = format!("meshes[{}].primitives[{}]", mesh.index(), p.index());
                starts.push((own.positions.len(), own.indices.len()));
                own.primitive(&p, &key, Mat4::IDENTITY, &buffers, uv_map(&p), needs_tangents(&p))?;
                own_materials.resize(own.indices.len(), group_of(p.material().index()));
            }
            Ok::<_, GltfError>((own, own_materials, starts))
        };
        let mut rigid_own = None;
        if super::gltf_deform::deforms(node) {
            use super::gltf_deform::Deformed;
            let (own, own_materials, starts) = node_space(&mut group_of)?;
            if own.indices.is_empty() {
                return Ok(true);
            }
            match deformation.node(node, path, world, own, &starts)? {
                Deformed::Still(posed) => {
                    triangle_materials.resize(out.indices.len(), 0);
                    triangle_materials.extend(&own_materials);
                    out.append(posed);
                    return Ok(true);
                }
                Deformed::Steps(mesh) => {
                    let triangle_materials = if with_materials { own_materials } else { Vec::new() };
                    deformed.push(DeformedNode { node: node.index(), mesh, triangle_materials });
                    return Ok(true);
                }
                Deformed::Rigid(morphed) => rigid_own = Some((morphed, own_materials)),
            }
        }
        if animation.moves(path) {
            let world_at = |x: f32| animation.world_at(path, window, x);
            let nkey = format!("nodes[{}]", node.index());
            // The node's primitives in its own space, for its bounds and, if it moves, its mesh.
            let (own, own_materials) = match rigid_own {
                Some(o) => o,
                None => {
                    let (own, own_materials, _) = node_space(&mut group_of)?;
                    (own, own_materials)
                }
            };
            if own.indices.is_empty() {
                return Ok(true);
            }
            let own_mesh = own.into_mesh();
            for x in gltf_animation::reference_times(range) {
                let w = world_at(x);
                if !w.is_finite()
                    || Mat3::from_mat4(w).determinant().abs() < crate::geometry::MIN_INVERTIBLE_DETERMINANT
                {
                    return Err(at(
                        nkey,
                        format!(
                            "the animated transform is singular or not finite at {} s (a zero scale?)",
                            window.seconds(x)
                        ),
                    ));
                }
            }
            match gltf_animation::motion_keys(world_at, range, own_mesh.bounds()) {
                Some(keys) => {
                    let mut own_mesh = own_mesh;
                    // A mirroring node keeps its front side, as a still one does (`primitive`):
                    // its determinant cannot change sign over the window without passing zero.
                    if Mat3::from_mat4(world_at(range.start)).determinant() < 0.0 {
                        for t in &mut own_mesh.indices {
                            t.swap(1, 2);
                        }
                    }
                    animated.push(AnimatedNode {
                        node: node.index(),
                        mesh: own_mesh,
                        triangle_materials: if with_materials { own_materials } else { Vec::new() },
                        keys,
                    });
                    return Ok(true);
                }
                // Still over the window: baked at its pose there.
                None => world = world_at(range.start),
            }
        }
        for p in mesh.primitives() {
            let key = format!("meshes[{}].primitives[{}]", mesh.index(), p.index());
            let before = out.indices.len();
            out.primitive(&p, &key, world, &buffers, uv_map(&p), needs_tangents(&p))?;
            let group = group_of(p.material().index());
            triangle_materials.resize(before, 0);
            triangle_materials.resize(out.indices.len(), group);
        }
        Ok(true)
    })?;
    if out.indices.is_empty() && animated.is_empty() && deformed.is_empty() {
        return Err(at(format!("scenes[{}]", scene.index()), "the scene has no triangles"));
    }
    let mesh = out.into_mesh();
    if !with_materials {
        return Ok(GltfMesh {
            mesh,
            files,
            materials: Vec::new(),
            triangle_materials: Vec::new(),
            alpha_masks: Vec::new(),
            animated,
            deformed,
            warnings,
        });
    }
    let mut materials = Vec::new();
    let mut alpha_masks = Vec::new();
    // The materials whose BLEND is read as MASK, and the emitting ones whose mask is dropped.
    let (mut blended, mut emitting_masks) = (Vec::new(), Vec::new());
    for g in &groups {
        let (material, mask) = match g.and_then(|i| doc.materials().nth(i)) {
            Some(m) => {
                let mkey = format!("materials[{}]", m.index().unwrap_or(0));
                let (material, mask) = material(&m, &buffers, &base, &mut files)?;
                if m.alpha_mode() == gltf::material::AlphaMode::Blend {
                    blended.push(mkey.clone());
                }
                if mask.is_some() && material.is_emissive() {
                    emitting_masks.push(mkey);
                    (material, None)
                } else {
                    (material, mask)
                }
            }
            None => {
                (Material::new(Bsdf::MetallicRoughness(MetallicRoughness::new(Vec3::ONE, 1.0, 1.0))), None)
            }
        };
        materials.push(material);
        alpha_masks.push(mask.map(std::sync::Arc::new));
    }
    if !blended.is_empty() {
        warnings.push(format!(
            "{}: alphaMode BLEND is rendered as MASK at alphaCutoff 0.5 (Strata does not blend)",
            blended.join(", ")
        ));
    }
    if !emitting_masks.is_empty() {
        warnings.push(format!(
            "{}: an emitting material's alpha mask is not imported (area lights emit from the whole \
             surface, so the surface stays whole)",
            emitting_masks.join(", ")
        ));
    }
    Ok(GltfMesh { mesh, files, materials, triangle_materials, alpha_masks, animated, deformed, warnings })
}

/// glTF material `m` as a [`MetallicRoughness`] material (see the module doc), and its alpha
/// mask ([`alpha_mask`]).
fn material(
    m: &gltf::Material,
    buffers: &[Vec<u8>],
    base: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<(Material, Option<AlphaMask>), GltfError> {
    let mkey = format!("materials[{}]", m.index().unwrap_or(0));
    let key = format!("{mkey}.pbrMetallicRoughness");
    let pbr = m.pbr_metallic_roughness();
    let unit = |x: f32| (0.0..=1.0).contains(&x);
    let [r, g, b, alpha] = pbr.base_color_factor();
    let base_color = Vec3::new(r, g, b);
    if !(unit(r) && unit(g) && unit(b)) {
        return Err(at(format!("{key}.baseColorFactor"), "each component must be in [0, 1]"));
    }
    let (metallic, roughness) = (pbr.metallic_factor(), pbr.roughness_factor());
    if !unit(metallic) {
        return Err(at(format!("{key}.metallicFactor"), "must be in [0, 1]"));
    }
    if !unit(roughness) {
        return Err(at(format!("{key}.roughnessFactor"), "must be in [0, 1]"));
    }
    let (transmission, ior) = transmission_and_ior(m, &mkey)?;
    let bsdf = if transmission > 0.0
        || m.transmission().and_then(|t| t.transmission_texture()).is_some()
        || ior != 1.5
    {
        Bsdf::PbrTransmission(PbrTransmission::new(base_color, metallic, roughness, transmission, ior))
    } else {
        Bsdf::MetallicRoughness(MetallicRoughness::new(base_color, metallic, roughness))
    };
    let masked = m.alpha_mode() != gltf::material::AlphaMode::Opaque;
    if masked && !unit(alpha) {
        return Err(at(format!("{key}.baseColorFactor"), "each component must be in [0, 1]"));
    }
    let mut texture_alpha = None;
    let colour = match pbr.base_color_texture() {
        None => None,
        Some(info) => {
            let (mut image, a) = image_texture_and_alpha(info.texture(), buffers, base, files, true)?;
            if masked {
                texture_alpha = a.map(|alpha| AlphaTexture {
                    width: image.width,
                    height: image.height,
                    alpha,
                    wrap: image.wrap,
                });
            }
            for t in &mut image.texels {
                *t *= base_color;
            }
            Some(Texture::Image(std::sync::Arc::new(image)))
        }
    };
    let mask = alpha_mask(m, &mkey, alpha, texture_alpha)?;
    let mut material = Material::with_texture(bsdf, colour);
    if let Some(info) = pbr.metallic_roughness_texture() {
        let image = image_texture(info.texture(), buffers, base, files, false)?;
        let texture = Texture::Image(std::sync::Arc::new(image));
        material =
            material.with_metallic_roughness(MetallicRoughnessTexture { texture, metallic, roughness });
    }
    if let Some(info) = m.transmission().and_then(|t| t.transmission_texture()) {
        // Linear data (the red channel), not sRGB colour.
        let image = image_texture(info.texture(), buffers, base, files, false)?;
        material = material.with_transmission_texture(Texture::Image(std::sync::Arc::new(image)));
    }
    if let Some(normal) = m.normal_texture() {
        let scale = normal.scale();
        if !scale.is_finite() {
            return Err(at(format!("{mkey}.normalTexture.scale"), "must be finite"));
        }
        // Linear data (encoded vectors), not sRGB colour.
        let image = image_texture(normal.texture(), buffers, base, files, false)?;
        let texture = Texture::Image(std::sync::Arc::new(image));
        material = material.with_normal_map(NormalMap { texture, scale });
    }
    Ok((emission(material, m, &mkey, buffers, base, files)?, mask))
}

/// The alpha mask of glTF material `m` (named `mkey`; spec §3.9.4, "Alpha Coverage"): none for
/// `OPAQUE`; for `MASK` its `alphaCutoff` (default 0.5; negative or NaN is an error naming
/// `materials[i].alphaCutoff`), for `BLEND` a cutoff of 0.5 (the caller warns); the alpha is
/// `factor` (`baseColorFactor`'s) times the base colour texture's `texture_alpha` (and the
/// vertices' `COLOR_0` alpha, which the mesh carries). A mask that hides nothing (every alpha
/// it can give is at least the cutoff, before vertex alphas) is the caller's to drop, per mesh.
fn alpha_mask(
    m: &gltf::Material,
    mkey: &str,
    factor: f32,
    texture_alpha: Option<AlphaTexture>,
) -> Result<Option<AlphaMask>, GltfError> {
    let cutoff = match m.alpha_mode() {
        gltf::material::AlphaMode::Opaque => return Ok(None),
        gltf::material::AlphaMode::Blend => 0.5,
        gltf::material::AlphaMode::Mask => {
            let cutoff = m.alpha_cutoff().unwrap_or(0.5);
            if cutoff.is_nan() || cutoff < 0.0 {
                return Err(at(format!("{mkey}.alphaCutoff"), format!("is {cutoff}; it must be at least 0")));
            }
            cutoff
        }
    };
    Ok(Some(AlphaMask { cutoff, factor, texture: texture_alpha }))
}

/// Material `m`'s (named `mkey`) `KHR_materials_transmission.transmissionFactor` (0 without
/// the extension) and `KHR_materials_ior.ior` (1.5 without), checked: the factor in [0, 1],
/// the index finite and more than 1 (Strata does not read the extension's `ior = 0`, a
/// perfect mirror, nor 1, an invisible interface).
fn transmission_and_ior(m: &gltf::Material, mkey: &str) -> Result<(f32, f32), GltfError> {
    let transmission = m.transmission().map_or(0.0, |t| t.transmission_factor());
    if !(0.0..=1.0).contains(&transmission) {
        return Err(at(
            format!("{mkey}.extensions.KHR_materials_transmission.transmissionFactor"),
            "must be in [0, 1]",
        ));
    }
    let ior = m.ior().unwrap_or(1.5);
    if !(ior.is_finite() && ior > 1.0) {
        return Err(at(format!("{mkey}.extensions.KHR_materials_ior.ior"), "must be finite and more than 1"));
    }
    Ok((transmission, ior))
}

/// `material` with glTF material `m`'s (named `mkey`) emission, if it emits: radiance
/// `emissiveFactor · KHR_materials_emissive_strength · emissiveTexture` (the texture
/// sRGB-decoded like `baseColorTexture`), from the front side only unless the material is
/// `doubleSided` (then from both: the spec flips the back face's normal). A factor or strength of zero,
/// or an all-black texture, emits nothing (and the texture is then not read).
fn emission(
    material: Material,
    m: &gltf::Material,
    mkey: &str,
    buffers: &[Vec<u8>],
    base: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<Material, GltfError> {
    let factor = Vec3::from(m.emissive_factor());
    if !factor.to_array().iter().all(|x| (0.0..=1.0).contains(x)) {
        return Err(at(format!("{mkey}.emissiveFactor"), "each component must be in [0, 1]"));
    }
    let strength = m.emissive_strength().unwrap_or(1.0);
    if !(strength.is_finite() && strength >= 0.0) {
        return Err(at(
            format!("{mkey}.extensions.KHR_materials_emissive_strength.emissiveStrength"),
            "must be finite and not negative",
        ));
    }
    let radiance = factor * strength;
    if !radiance.is_finite() {
        return Err(at(
            format!("{mkey}.extensions.KHR_materials_emissive_strength.emissiveStrength"),
            "emissiveFactor times emissiveStrength is not finite",
        ));
    }
    if radiance == Vec3::ZERO {
        return Ok(material);
    }
    match m.emissive_texture() {
        None => Ok(material.emitting(radiance, m.double_sided())),
        Some(info) => {
            let image = image_texture(info.texture(), buffers, base, files, true)?;
            let texture = Texture::Image(std::sync::Arc::new(image));
            if texture.max_component() <= 0.0 {
                return Ok(material);
            }
            Ok(material.emitting(radiance, m.double_sided()).with_emission_texture(texture))
        }
    }
}

/// The image texture `texture` names, decoded (sRGB → linear when `srgb`) with its
/// sampler's wrap modes: from a buffer view, a `data:` URI or a file beside the glTF file.
fn image_texture(
    texture: gltf::texture::Texture,
    buffers: &[Vec<u8>],
    base: &Path,
    files: &mut Vec<PathBuf>,
    srgb: bool,
) -> Result<ImageTexture, GltfError> {
    Ok(image_texture_and_alpha(texture, buffers, base, files, srgb)?.0)
}

/// [`image_texture`], and the image's alpha channel (`A`, linear), if it has one.
fn image_texture_and_alpha(
    texture: gltf::texture::Texture,
    buffers: &[Vec<u8>],
    base: &Path,
    files: &mut Vec<PathBuf>,
    srgb: bool,
) -> Result<(ImageTexture, Option<Vec<f32>>), GltfError> {
    // The texture coordinates it reads were checked and baked into the vertices (`UvMap`).
    let image = texture.source();
    let ikey = format!("images[{}]", image.index());
    let ext = |mime: &str| match mime {
        "image/png" => Ok("png"),
        "image/jpeg" => Ok("jpg"),
        other => {
            Err(at(format!("{ikey}.mimeType"), format!("{other}: only image/png and image/jpeg are read")))
        }
    };
    let (name, bytes): (PathBuf, Vec<u8>) = match image.source() {
        gltf::image::Source::View { view, mime_type } => {
            let data = &buffers[view.buffer().index()];
            let end =
                view.offset().checked_add(view.length()).filter(|&e| e <= data.len()).ok_or_else(|| {
                    at(
                        format!("bufferViews[{}]", view.index()),
                        format!("runs past the end of buffers[{}]", view.buffer().index()),
                    )
                })?;
            (PathBuf::from(format!("{ikey}.{}", ext(mime_type)?)), data[view.offset()..end].to_vec())
        }
        gltf::image::Source::Uri { uri, mime_type } => {
            if let Some(rest) = uri.strip_prefix("data:") {
                let (mime, payload) = rest
                    .split_once(";base64,")
                    .ok_or_else(|| at(format!("{ikey}.uri"), "a data: URI must be base64 (`;base64,`)"))?;
                let mime = mime_type.unwrap_or(mime);
                let bytes = base64::engine::general_purpose::STANDARD
                    .decode(payload)
                    .map_err(|e| at(format!("{ikey}.uri"), format!("bad base64: {e}")))?;
                (PathBuf::from(format!("{ikey}.{}", ext(mime)?)), bytes)
            } else if uri.contains("://") {
                return Err(at(
                    format!("{ikey}.uri"),
                    format!("{uri}: only data: URIs and relative files are read"),
                ));
            } else {
                let file = base.join(percent_decode(uri));
                let bytes =
                    crate::fsutil::read_input(&file, crate::fsutil::MAX_IMAGE_BYTES).map_err(|e| {
                        GltfError::Open(format!("{ikey}.uri: cannot read {}: {e}", file.display()))
                    })?;
                files.push(file.clone());
                (file, bytes)
            }
        }
    };
    let decoded = crate::image_io::decode_image(&name, &bytes).map_err(|e| at(&ikey, e.to_string()))?;
    let mut image = ImageTexture::from_image(&decoded, srgb).map_err(|e| at(&ikey, e.to_string()))?;
    if image.texels.is_empty() {
        return Err(at(ikey, "the image is empty"));
    }
    let wrap = |w: gltf::texture::WrappingMode| match w {
        gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
        gltf::texture::WrappingMode::ClampToEdge => Wrap::Clamp,
        gltf::texture::WrappingMode::MirroredRepeat => Wrap::Mirror,
    };
    image.wrap = [wrap(texture.sampler().wrap_s()), wrap(texture.sampler().wrap_t())];
    let alpha = decoded.channel("A").map(|a| {
        let n = decoded.channels.len();
        decoded.pixels.chunks_exact(n).map(|p| p[a]).collect()
    });
    Ok((image, alpha))
}

/// A `KHR_texture_transform`: offset, rotation (radians), scale and the `texCoord` override.
type TextureTransform = ([f32; 2], f32, [f32; 2], Option<u32>);

/// Which texture coordinates a material's textures read: the set `TEXCOORD_<set>` and the
/// `KHR_texture_transform` in glTF's uv space, `u' = a·u + b·v + c`, `v' = d·u + e·v + f`
/// (`[a, b, c, d, e, f]`), before the `v` flip. The importer bakes it into the vertices of the
/// material's primitives, so it must be the same for every texture of the material.
#[derive(Clone, Copy, Debug, PartialEq)]
struct UvMap {
    set: u32,
    transform: [f32; 6],
}

impl UvMap {
    /// `TEXCOORD_0` as it is.
    const PLAIN: UvMap = UvMap { set: 0, transform: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0] };

    /// The map of texture reference `info` (named `key`): its `texCoord`, or its transform's
    /// override, and the transform `T · R · S` of the extension (offset, rotation
    /// counter-clockwise in uv, scale): `u' = sx·u·cos r + sy·v·sin r + ox`,
    /// `v' = sy·v·cos r − sx·u·sin r + oy`, as the extension's example (its "lower left
    /// quadrant, rotated clockwise 90°") and its implementations (Cesium, three.js) read it.
    fn of(info: &gltf::texture::Info, key: &str) -> Result<UvMap, GltfError> {
        let transform =
            info.texture_transform().map(|t| (t.offset(), t.rotation(), t.scale(), t.tex_coord()));
        UvMap::of_parts(info.tex_coord(), transform, key)
    }

    /// The map of a `normalTexture` (named `key`): the `gltf` crate has no typed
    /// `KHR_texture_transform` on it, so the extension's JSON is read here (its defaults:
    /// offset 0, rotation 0, scale 1, no `texCoord`).
    fn of_normal(info: &gltf::material::NormalTexture, key: &str) -> Result<UvMap, GltfError> {
        let transform = match info.extension_value("KHR_texture_transform") {
            None => None,
            Some(v) => {
                let tkey = format!("{key}.extensions.KHR_texture_transform");
                let bad = |what: &str| {
                    at(
                        format!("{tkey}.{what}"),
                        "is not a number or an array of two numbers as the extension says",
                    )
                };
                let pair = |what: &str, default: [f32; 2]| match v.get(what) {
                    None => Ok(default),
                    Some(x) => match x.as_array().map(|a| a.iter().map(|e| e.as_f64()).collect::<Vec<_>>()) {
                        Some(a) if a.len() == 2 && a.iter().all(Option::is_some) => {
                            Ok([a[0].unwrap_or(0.0) as f32, a[1].unwrap_or(0.0) as f32])
                        }
                        _ => Err(bad(what)),
                    },
                };
                let offset = pair("offset", [0.0, 0.0])?;
                let scale = pair("scale", [1.0, 1.0])?;
                let rotation = match v.get("rotation") {
                    None => 0.0,
                    Some(x) => x.as_f64().ok_or_else(|| bad("rotation"))? as f32,
                };
                let set = match v.get("texCoord") {
                    None => None,
                    Some(x) => Some(
                        x.as_u64()
                            .and_then(|n| u32::try_from(n).ok())
                            .ok_or_else(|| at(format!("{tkey}.texCoord"), "is not a set index"))?,
                    ),
                };
                Some((offset, rotation, scale, set))
            }
        };
        UvMap::of_parts(info.tex_coord(), transform, key)
    }

    /// The map of set `set` through an optional transform (see [`UvMap::of`]).
    fn of_parts(set: u32, transform: Option<TextureTransform>, key: &str) -> Result<UvMap, GltfError> {
        let mut map = UvMap { set, ..UvMap::PLAIN };
        if let Some(([ox, oy], r, [sx, sy], set)) = transform {
            let tkey = format!("{key}.extensions.KHR_texture_transform");
            if ![ox, oy, r, sx, sy].iter().all(|x| x.is_finite()) {
                return Err(at(tkey, "offset, rotation and scale must be finite"));
            }
            let (sin, cos) = r.sin_cos();
            map.transform = [sx * cos, sy * sin, ox, -sx * sin, sy * cos, oy];
            if let Some(set) = set {
                if set > 1 {
                    return Err(at(format!("{tkey}.texCoord"), "only TEXCOORD_0 and TEXCOORD_1 are read"));
                }
                map.set = set;
            }
        }
        if map.set > 1 {
            return Err(at(format!("{key}.texCoord"), "only TEXCOORD_0 and TEXCOORD_1 are read"));
        }
        Ok(map)
    }

    /// The map shared by every texture material `m` has that Strata reads (its base colour,
    /// metallic-roughness, normal and, when it emits, emissive textures); [`UvMap::PLAIN`] without
    /// textures. Textures of one material that read different coordinates are an error naming
    /// the second.
    fn of_material(m: &gltf::Material) -> Result<UvMap, GltfError> {
        let mkey = format!("materials[{}]", m.index().unwrap_or(0));
        let pbr = m.pbr_metallic_roughness();
        let emits = Vec3::from(m.emissive_factor()) * m.emissive_strength().unwrap_or(1.0) != Vec3::ZERO;
        let textures = [
            (pbr.base_color_texture(), format!("{mkey}.pbrMetallicRoughness.baseColorTexture")),
            (
                pbr.metallic_roughness_texture(),
                format!("{mkey}.pbrMetallicRoughness.metallicRoughnessTexture"),
            ),
            (m.emissive_texture().filter(|_| emits), format!("{mkey}.emissiveTexture")),
            (
                m.transmission().and_then(|t| t.transmission_texture()),
                format!("{mkey}.extensions.KHR_materials_transmission.transmissionTexture"),
            ),
        ];
        let normal = m.normal_texture().map(|n| {
            let key = format!("{mkey}.normalTexture");
            (UvMap::of_normal(&n, &key), key)
        });
        let maps = textures
            .into_iter()
            .filter_map(|(info, key)| info.map(|info| (UvMap::of(&info, &key), key)))
            .chain(normal);
        let mut first: Option<(UvMap, String)> = None;
        for (map, key) in maps {
            let map = map?;
            match &first {
                None => first = Some((map, key)),
                Some((m0, k0)) if *m0 != map => {
                    return Err(at(
                        key,
                        format!(
                            "reads TEXCOORD_{} with transform {:?} but {k0} reads TEXCOORD_{} with {:?}; \
                             Strata needs every texture of a material to read the same coordinates",
                            map.set, map.transform, m0.set, m0.transform
                        ),
                    ));
                }
                Some(_) => {}
            }
        }
        Ok(first.map_or(UvMap::PLAIN, |(m, _)| m))
    }

    /// Strata's texture coordinates of glTF's `[u, v]`: transformed, then `v` flipped.
    #[inline]
    fn apply(&self, [u, v]: [f32; 2]) -> Vec2 {
        if *self == UvMap::PLAIN {
            return Vec2::new(u, 1.0 - v);
        }
        let [a, b, c, d, e, f] = self.transform;
        Vec2::new(a * u + b * v + c, 1.0 - (d * u + e * v + f))
    }
}

/// `mesh` cut into one mesh per material: triangle `t` goes with `materials[groups[t]]`
/// (vertices renumbered, every time step and attribute kept); groups with no triangle are left
/// out. A part of a material with an alpha mask (`alpha_masks[g]`, [`GltfMesh::alpha_masks`])
/// carries it with its vertex alphas, unless the mask hides nothing of it.
pub fn split_by_material(
    mesh: &TriangleMesh,
    groups: &[u32],
    materials: Vec<Material>,
    alpha_masks: &[Option<std::sync::Arc<AlphaMask>>],
) -> Vec<(TriangleMesh, Material)> {
    let n = mesh.positions.first().map_or(0, Vec::len);
    let mut out = Vec::new();
    for (g, material) in materials.into_iter().enumerate() {
        let mut remap = vec![u32::MAX; n];
        let mut order: Vec<u32> = Vec::new();
        let mut indices = Vec::new();
        for (tri, &group) in mesh.indices.iter().zip(groups) {
            if group as usize != g {
                continue;
            }
            indices.push(tri.map(|i| {
                let r = &mut remap[i as usize];
                if *r == u32::MAX {
                    *r = order.len() as u32;
                    order.push(i);
                }
                *r
            }));
        }
        if indices.is_empty() {
            continue;
        }
        let pick = |v: &Vec<Vec3>| order.iter().map(|&i| v[i as usize]).collect::<Vec<_>>();
        let alphas: Option<Vec<f32>> =
            mesh.alphas.as_ref().map(|a| order.iter().map(|&i| a[i as usize]).collect());
        let min_alpha = alphas.as_ref().map_or(1.0, |a| a.iter().copied().fold(1.0, f32::min));
        // Only a mask that can hide part of this mesh is kept (a mask that hides nothing would
        // cost every ray an alpha test for no change).
        let alpha_mask = alpha_masks.get(g).cloned().flatten().filter(|m| !m.covers_everywhere(min_alpha));
        let part = TriangleMesh {
            positions: mesh.positions.iter().map(pick).collect(),
            normals: mesh.normals.as_ref().map(|steps| steps.iter().map(pick).collect()),
            uvs: mesh.uvs.as_ref().map(|uv| order.iter().map(|&i| uv[i as usize]).collect()),
            colors: mesh.colors.as_ref().map(pick),
            // Only parts with a normal-mapped material keep tangents (the others stay poolable).
            tangents: mesh
                .tangents
                .as_ref()
                .filter(|_| material.normal_map().is_some())
                .map(|t| order.iter().map(|&i| t[i as usize]).collect()),
            alphas: alphas.filter(|_| alpha_mask.is_some()),
            alpha_mask,
            indices,
        };
        out.push((part, material));
    }
    out
}

/// The merged mesh being built.
#[derive(Default)]
pub(super) struct Parts {
    pub(super) positions: Vec<Vec3>,
    pub(super) normals: Vec<Vec3>,
    pub(super) uvs: Vec<Vec2>,
    pub(super) colors: Vec<Vec3>,
    /// `COLOR_0`'s alpha (1 where it has none), for alpha masks.
    pub(super) alphas: Vec<f32>,
    /// Whether `COLOR_0` is read (with materials only).
    pub(super) read_colors: bool,
    pub(super) any_colors: bool,
    pub(super) any_alphas: bool,
    pub(super) indices: Vec<[u32; 3]>,
    pub(super) any_normals: bool,
    pub(super) any_uvs: bool,
    /// Tangents (zero on primitives without a normal-mapped material).
    pub(super) tangents: Vec<Vec4>,
    pub(super) any_tangents: bool,
    /// Per vertex, the index of the primitive's vertex (its accessors' element) it was made
    /// from, for the per-vertex data of morph targets and skins ([`super::gltf_deform`]).
    pub(super) sources: Vec<u32>,
}

impl Parts {
    /// The mesh of everything appended.
    pub(super) fn into_mesh(self) -> TriangleMesh {
        let mut mesh = TriangleMesh::new(self.positions, self.indices);
        mesh.normals = self.any_normals.then_some(vec![self.normals]);
        mesh.uvs = self.any_uvs.then_some(self.uvs);
        mesh.colors = self.any_colors.then_some(self.colors);
        mesh.alphas = self.any_alphas.then_some(self.alphas);
        mesh.tangents = self.any_tangents.then_some(self.tangents);
        mesh
    }

    /// Appends primitive `p` (named `key`), placed by `world`, its texture coordinates those
    /// `uv_map` says (its material's), with tangents if `tangents` (its material has a normal
    /// map).
    fn primitive(
        &mut self,
        p: &gltf::Primitive,
        key: &str,
        world: Mat4,
        buffers: &[Vec<u8>],
        uv_map: UvMap,
        tangents: bool,
    ) -> Result<(), GltfError> {
        let data = |b: gltf::Buffer| buffers.get(b.index()).map(Vec::as_slice);
        let reader = p.reader(data);
        let pos_acc =
            p.get(&Semantic::Positions).ok_or_else(|| at(format!("{key}.attributes"), "has no POSITION"))?;
        let pkey = format!("{key}.attributes.POSITION");
        check_accessor(&pos_acc, &pkey, Dimensions::Vec3, &[DataType::F32], buffers)?;
        let local: Vec<Vec3> =
            reader.read_positions().ok_or_else(|| at(&pkey, "cannot be read"))?.map(Vec3::from).collect();
        if let Some(v) = local.iter().position(|p| !p.is_finite()) {
            return Err(at(pkey, format!("vertex {v} is not finite")));
        }
        let n = local.len();
        let normals: Option<Vec<Vec3>> = match p.get(&Semantic::Normals) {
            None => None,
            Some(a) => {
                let nkey = format!("{key}.attributes.NORMAL");
                check_accessor(&a, &nkey, Dimensions::Vec3, &[DataType::F32], buffers)?;
                let v: Vec<Vec3> = reader
                    .read_normals()
                    .ok_or_else(|| at(&nkey, "cannot be read"))?
                    .map(Vec3::from)
                    .collect();
                if v.len() != n {
                    return Err(at(nkey, format!("{} normals for {n} positions", v.len())));
                }
                if let Some(i) = v.iter().position(|p| !p.is_finite()) {
                    return Err(at(nkey, format!("normal {i} is not finite")));
                }
                Some(v)
            }
        };
        let set = uv_map.set;
        let uvs: Option<Vec<Vec2>> = match p.get(&Semantic::TexCoords(set)) {
            None if set > 0 => {
                return Err(at(
                    format!("{key}.attributes"),
                    format!("has no TEXCOORD_{set}, which its material's textures read"),
                ))
            }
            None => None,
            Some(a) => {
                let tkey = format!("{key}.attributes.TEXCOORD_{set}");
                check_accessor(
                    &a,
                    &tkey,
                    Dimensions::Vec2,
                    &[DataType::F32, DataType::U8, DataType::U16],
                    buffers,
                )?;
                let v: Vec<Vec2> = reader
                    .read_tex_coords(set)
                    .ok_or_else(|| at(&tkey, "cannot be read"))?
                    .into_f32()
                    .map(|uv| uv_map.apply(uv))
                    .collect();
                if v.len() != n {
                    return Err(at(tkey, format!("{} texture coordinates for {n} positions", v.len())));
                }
                if let Some(i) = v.iter().position(|p| !p.is_finite()) {
                    return Err(at(tkey, format!("texture coordinate {i} is not finite")));
                }
                Some(v)
            }
        };
        // COLOR_0 as RGBA (alpha 1 for a VEC3 accessor), its alpha kept for alpha masks.
        let (colors, alphas): (Option<Vec<Vec3>>, Option<Vec<f32>>) = match p
            .get(&Semantic::Colors(0))
            .filter(|_| self.read_colors)
        {
            None => (None, None),
            Some(a) => {
                let ckey = format!("{key}.attributes.COLOR_0");
                let rgba = a.dimensions() == Dimensions::Vec4;
                let dims = if rgba { Dimensions::Vec4 } else { Dimensions::Vec3 };
                check_accessor(&a, &ckey, dims, &[DataType::F32, DataType::U8, DataType::U16], buffers)?;
                let v: Vec<glam::Vec4> = reader
                    .read_colors(0)
                    .ok_or_else(|| at(&ckey, "cannot be read"))?
                    .into_rgba_f32()
                    .map(Vec4::from)
                    .collect();
                if v.len() != n {
                    return Err(at(ckey, format!("{} colours for {n} positions", v.len())));
                }
                if let Some(i) = v.iter().position(|c| !(c.min_element() >= 0.0 && c.max_element() <= 1.0)) {
                    return Err(at(ckey, format!("colour {i} is not in [0, 1]")));
                }
                let alphas = rgba.then(|| v.iter().map(|c| c.w).collect());
                (Some(v.into_iter().map(Vec4::truncate).collect()), alphas)
            }
        };
        // The vertex list of the primitive's mode, then its triangles.
        let list: Vec<u32> = match p.indices() {
            None => (0..n as u32).collect(),
            Some(a) => {
                let ikey = format!("{key}.indices");
                check_accessor(
                    &a,
                    &ikey,
                    Dimensions::Scalar,
                    &[DataType::U8, DataType::U16, DataType::U32],
                    buffers,
                )?;
                let v: Vec<u32> =
                    reader.read_indices().ok_or_else(|| at(&ikey, "cannot be read"))?.into_u32().collect();
                if let Some(&i) = v.iter().find(|&&i| i as usize >= n) {
                    return Err(at(ikey, format!("index {i} is past the last vertex ({})", n - 1)));
                }
                v
            }
        };
        let mut tris: Vec<[u32; 3]> = match p.mode() {
            Mode::Triangles => {
                if !list.len().is_multiple_of(3) {
                    return Err(at(
                        format!("{key}.mode"),
                        format!("TRIANGLES with {} vertices (not a multiple of 3)", list.len()),
                    ));
                }
                list.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect()
            }
            // The spec's orders: strip triangle i is (v_i, v_{i+1+i%2}, v_{i+2-i%2}); fan
            // triangle i is (v_{i+1}, v_{i+2}, v_0), the same triangle as (v_0, v_{i+1}, v_{i+2}).
            Mode::TriangleStrip => (0..list.len().saturating_sub(2))
                .map(|i| [list[i], list[i + 1 + i % 2], list[i + 2 - i % 2]])
                .collect(),
            Mode::TriangleFan => {
                (1..list.len().saturating_sub(1)).map(|i| [list[0], list[i], list[i + 1]]).collect()
            }
            m => {
                return Err(at(
                    format!("{key}.mode"),
                    format!("{m:?} is not a surface (only triangles are rendered)"),
                ))
            }
        };
        // Tangents, per triangle corner in the primitive's own space (before any winding swap):
        // the file's TANGENT where it has normals too (glTF: without NORMAL, "the provided
        // tangents (if present) MUST be ignored"), else MikkTSpace's.
        let file_tangents: Option<Vec<Vec4>> = match p.get(&Semantic::Tangents) {
            Some(a) if tangents && normals.is_some() => {
                let tkey = format!("{key}.attributes.TANGENT");
                check_accessor(&a, &tkey, Dimensions::Vec4, &[DataType::F32], buffers)?;
                let v: Vec<Vec4> = reader
                    .read_tangents()
                    .ok_or_else(|| at(&tkey, "cannot be read"))?
                    .map(Vec4::from)
                    .collect();
                if v.len() != n {
                    return Err(at(tkey, format!("{} tangents for {n} positions", v.len())));
                }
                if let Some(i) = v.iter().position(|t| !t.is_finite() || t.w == 0.0) {
                    return Err(at(tkey, format!("tangent {i} is not finite or its w (handedness) is 0")));
                }
                Some(v)
            }
            _ => None,
        };
        let mut corners: Option<Vec<[Vec4; 3]>> = match &file_tangents {
            Some(v) => Some(tris.iter().map(|t| t.map(|i| v[i as usize])).collect()),
            None if tangents => Some(mikktspace_tangents(&local, normals.as_deref(), uvs.as_deref(), &tris)),
            None => None,
        };
        let linear = Mat3::from_mat4(world);
        let mirror = linear.determinant() < 0.0;
        if mirror {
            for t in &mut tris {
                t.swap(1, 2);
            }
            for c in corners.iter_mut().flatten() {
                c.swap(1, 2);
            }
        }
        // A tangent maps by the linear part; a mirror reverses its handedness.
        let world_tangent = |t: Vec4| {
            if t == Vec4::ZERO {
                t
            } else {
                (linear * t.truncate()).extend(if mirror { -t.w } else { t.w })
            }
        };
        // One tangent per vertex if every corner of a vertex has the same (always for the
        // file's; MikkTSpace's differ only where a vertex is shared across a uv mirror seam or
        // a smoothing split), else each triangle gets vertices of its own.
        let per_vertex: Option<Vec<Vec4>> = match &corners {
            None => Some(vec![Vec4::ZERO; n]),
            Some(c) => {
                let mut v: Vec<Option<Vec4>> = vec![None; n];
                let mut same = true;
                for (t, c) in tris.iter().zip(c) {
                    for (&i, &ct) in t.iter().zip(c) {
                        match v[i as usize] {
                            None => v[i as usize] = Some(ct),
                            Some(old) => same &= old == ct,
                        }
                    }
                }
                same.then(|| v.into_iter().map(|t| world_tangent(t.unwrap_or(Vec4::ZERO))).collect())
            }
        };
        let normal_matrix = linear.inverse().transpose();
        let world_pos: Vec<Vec3> = local.iter().map(|&q| world.transform_point3(q)).collect();
        let base = self.positions.len() as u32;
        match (&normals, per_vertex) {
            (Some(nv), Some(tv)) => {
                self.positions.extend(&world_pos);
                self.normals.extend(nv.iter().map(|&v| (normal_matrix * v).normalize_or_zero()));
                self.uvs.extend((0..n).map(|i| uvs.as_ref().map_or(Vec2::ZERO, |u| u[i])));
                self.colors.extend((0..n).map(|i| colors.as_ref().map_or(Vec3::ONE, |c| c[i])));
                self.alphas.extend((0..n).map(|i| alphas.as_ref().map_or(1.0, |a| a[i])));
                self.tangents.extend(tv);
                self.sources.extend(0..n as u32);
                self.indices.extend(tris.iter().map(|t| t.map(|i| base + i)));
                self.any_normals = true;
            }
            _ => {
                // Three vertices of its own per triangle: flat (each with the face normal), or
                // smooth with tangents that differ between a vertex's triangles.
                for (k, t) in tris.iter().enumerate() {
                    let [a, b, c] = t.map(|i| world_pos[i as usize]);
                    let face = (b - a).cross(c - a).normalize_or_zero();
                    self.positions.extend([a, b, c]);
                    match &normals {
                        None => self.normals.extend([face; 3]),
                        Some(nv) => {
                            self.normals
                                .extend(t.map(|i| (normal_matrix * nv[i as usize]).normalize_or_zero()));
                            self.any_normals = true;
                        }
                    }
                    self.uvs.extend(t.map(|i| uvs.as_ref().map_or(Vec2::ZERO, |u| u[i as usize])));
                    self.colors.extend(t.map(|i| colors.as_ref().map_or(Vec3::ONE, |c| c[i as usize])));
                    self.alphas.extend(t.map(|i| alphas.as_ref().map_or(1.0, |a| a[i as usize])));
                    self.tangents
                        .extend(corners.as_ref().map_or([Vec4::ZERO; 3], |c| c[k].map(world_tangent)));
                    self.sources.extend(t);
                    let v = base + 3 * k as u32;
                    self.indices.push([v, v + 1, v + 2]);
                }
            }
        }
        self.any_tangents |= tangents;
        self.any_uvs |= uvs.is_some();
        self.any_colors |= colors.is_some();
        self.any_alphas |= alphas.is_some();
        Ok(())
    }
}

/// MikkTSpace tangents (`bevy_mikktspace`, byte-identical to Mikkelsen's reference code) of
/// triangles `tris` over `positions` with per-vertex `normals` (else each triangle's face
/// normal) and texture coordinates `uvs` (Strata's: `v` up, so the bitangent `w · (n × t)`
/// points along increasing Strata `v`, the image's up, as glTF's normal textures encode it),
/// per triangle corner. A corner MikkTSpace gives no tangent (a degenerate triangle without
/// neighbours, no texture coordinates) gets zero: no normal mapping there.
fn mikktspace_tangents(
    positions: &[Vec3],
    normals: Option<&[Vec3]>,
    uvs: Option<&[Vec2]>,
    tris: &[[u32; 3]],
) -> Vec<[Vec4; 3]> {
    struct Mikk<'a> {
        positions: &'a [Vec3],
        normals: Option<&'a [Vec3]>,
        uvs: Option<&'a [Vec2]>,
        tris: &'a [[u32; 3]],
        out: Vec<[Vec4; 3]>,
    }
    impl bevy_mikktspace::Geometry for Mikk<'_> {
        fn num_faces(&self) -> usize {
            self.tris.len()
        }
        fn num_vertices_of_face(&self, _face: usize) -> usize {
            3
        }
        fn position(&self, face: usize, vert: usize) -> [f32; 3] {
            self.positions[self.tris[face][vert] as usize].to_array()
        }
        fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
            match self.normals {
                Some(n) => n[self.tris[face][vert] as usize].to_array(),
                None => {
                    let [a, b, c] = self.tris[face].map(|i| self.positions[i as usize]);
                    (b - a).cross(c - a).normalize_or_zero().to_array()
                }
            }
        }
        fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
            self.uvs.map_or([0.0; 2], |u| u[self.tris[face][vert] as usize].to_array())
        }
        fn set_tangent(&mut self, ts: Option<bevy_mikktspace::TangentSpace>, face: usize, vert: usize) {
            self.out[face][vert] = ts.map_or(Vec4::ZERO, |t| Vec4::from(t.tangent_encoded()));
        }
    }
    let mut m = Mikk { positions, normals, uvs, tris, out: vec![[Vec4::ZERO; 3]; tris.len()] };
    // The error type has no values (`GenerateTangentSpaceError` is an empty enum).
    let _ = bevy_mikktspace::generate_tangents(&mut m);
    m.out
}

/// What the nodes of a glTF file's scene place besides meshes, for reading the file as a
/// whole scene ([`super::gltf_scene`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GltfContents {
    /// A node places a camera (the one [`load_gltf_camera`] picks by default).
    pub has_camera: bool,
    /// That camera's `aspectRatio` (width / height), where it is a perspective one that has it.
    pub aspect_ratio: Option<f32>,
    /// How many `KHR_lights_punctual` lights the nodes place.
    pub lights: usize,
}

/// The cameras and lights the nodes of the file's scene place ([`GltfContents`]).
pub fn load_gltf_contents(path: &Path) -> Result<GltfContents, GltfError> {
    let doc = read(path)?;
    let scene = shown_scene(&doc)?;
    let mut out = GltfContents::default();
    walk_nodes(&doc, &scene, |node, _| {
        if let (Some(c), false) = (node.camera(), out.has_camera) {
            out.has_camera = true;
            if let gltf::camera::Projection::Perspective(p) = c.projection() {
                out.aspect_ratio = p.aspect_ratio().filter(|a| a.is_finite() && *a > 0.0);
            }
        }
        out.lights += usize::from(node.light().is_some());
        Ok(true)
    })?;
    Ok(out)
}

/// The glTF extensions Strata reads (any other in `extensionsUsed` is read past, and one in
/// `extensionsRequired` is an error).
pub const READ_EXTENSIONS: [&str; 5] = [
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_transmission",
    "KHR_texture_transform",
];

/// What a glTF file holds, as `strata info FILE.glb` lists it: the counts of what the shown
/// scene imports (at time 0 of its animations), the file's materials, cameras, lights and
/// animations by name, and the extensions it uses that Strata reads past.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct GltfSummary {
    /// Meshes in the file.
    pub meshes: usize,
    /// Triangles and vertices the shown scene's nodes place, as imported (a flat-shaded
    /// primitive has three vertices of its own per triangle).
    pub triangles: usize,
    pub vertices: usize,
    /// Each material's name, or `materials[i]` for one without.
    pub materials: Vec<String>,
    /// Each camera: its name (or `cameras[i]`) and projection.
    pub cameras: Vec<String>,
    /// Each `KHR_lights_punctual` light: its name (or `lights[i]`) and type.
    pub lights: Vec<String>,
    /// Each emitting material (`emissiveFactor · KHR_materials_emissive_strength` not black):
    /// its name (or `materials[i]`) and its largest radiance component, which an
    /// `emissiveTexture` multiplies. Such materials are area lights.
    pub emissive: Vec<String>,
    pub animations: Vec<GltfAnimationSummary>,
    /// Each mesh with morph targets: its name (or `meshes[i]`) and its target count.
    pub morph_targets: Vec<String>,
    /// Each skin: its name (or `skins[i]`) and its joint count.
    pub skins: Vec<String>,
    /// `extensionsUsed` that Strata does not read ([`READ_EXTENSIONS`]).
    pub ignored_extensions: Vec<String>,
    /// What the importer reads past, one line each.
    pub warnings: Vec<String>,
}

/// One animation of a glTF file.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct GltfAnimationSummary {
    /// Its name, or `animations[i]`.
    pub name: String,
    pub channels: usize,
    /// The first and last key time over its channels, in seconds.
    pub start: f32,
    pub end: f32,
}

/// Reads the glTF file at `path` as the importer does and summarises it ([`GltfSummary`]).
pub fn summarize_gltf(path: &Path) -> Result<GltfSummary, GltfError> {
    let loaded = load_gltf_with_materials(path)?;
    let doc = read(path)?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let buffers = buffers(&doc, &base, &mut Vec::new())?;
    let named = |name: Option<&str>, key: String| name.map_or(key, |n| format!("\"{n}\""));
    let meshes = std::iter::once(&loaded.mesh)
        .chain(loaded.animated.iter().map(|a| &a.mesh))
        .chain(loaded.deformed.iter().map(|d| &d.mesh));
    let (triangles, vertices) =
        meshes.fold((0, 0), |(t, v), m| (t + m.indices.len(), v + m.positions.first().map_or(0, Vec::len)));
    let mut animations = Vec::new();
    for anim in doc.animations() {
        let (mut start, mut end) = (f32::INFINITY, f32::NEG_INFINITY);
        for channel in anim.channels() {
            let reader = channel.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
            for t in reader.read_inputs().into_iter().flatten() {
                (start, end) = (start.min(t), end.max(t));
            }
        }
        if start > end {
            (start, end) = (0.0, 0.0);
        }
        let name = named(anim.name(), format!("animations[{}]", anim.index()));
        animations.push(GltfAnimationSummary { name, channels: anim.channels().count(), start, end });
    }
    Ok(GltfSummary {
        meshes: doc.meshes().len(),
        triangles,
        vertices,
        materials: doc
            .materials()
            .map(|m| named(m.name(), format!("materials[{}]", m.index().unwrap_or(0))))
            .collect(),
        cameras: doc
            .cameras()
            .map(|c| {
                let kind = match c.projection() {
                    gltf::camera::Projection::Perspective(p) => {
                        format!("perspective, yfov {:.1}°", p.yfov().to_degrees())
                    }
                    gltf::camera::Projection::Orthographic(_) => "orthographic".to_string(),
                };
                format!("{} ({kind})", named(c.name(), format!("cameras[{}]", c.index())))
            })
            .collect(),
        lights: doc
            .lights()
            .into_iter()
            .flatten()
            .map(|l| {
                let kind = match l.kind() {
                    gltf::khr_lights_punctual::Kind::Directional => "directional",
                    gltf::khr_lights_punctual::Kind::Point => "point",
                    gltf::khr_lights_punctual::Kind::Spot { .. } => "spot",
                };
                format!("{} ({kind})", named(l.name(), format!("lights[{}]", l.index())))
            })
            .collect(),
        emissive: doc
            .materials()
            .filter_map(|m| {
                let radiance = Vec3::from(m.emissive_factor()) * m.emissive_strength().unwrap_or(1.0);
                (radiance.max_element() > 0.0).then(|| {
                    let name = named(m.name(), format!("materials[{}]", m.index().unwrap_or(0)));
                    format!("{name} (radiance up to {})", radiance.max_element())
                })
            })
            .collect(),
        animations,
        morph_targets: doc
            .meshes()
            .filter_map(|m| {
                let n = m.primitives().next().map_or(0, |p| p.morph_targets().len());
                (n > 0)
                    .then(|| format!("{} ({n} targets)", named(m.name(), format!("meshes[{}]", m.index()))))
            })
            .collect(),
        skins: doc
            .skins()
            .map(|s| {
                let name = named(s.name(), format!("skins[{}]", s.index()));
                format!("{name} ({} joints)", s.joints().count())
            })
            .collect(),
        ignored_extensions: doc
            .extensions_used()
            .filter(|e| !READ_EXTENSIONS.contains(e))
            .map(str::to_string)
            .collect(),
        warnings: loaded.warnings,
    })
}

/// A camera of a glTF file: its node's world placement (over the shutter, where an animation
/// moves it) and its projection.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfCamera {
    /// Camera-to-world keys (glTF cameras look down −z with +y up, as Strata's do): one, at
    /// time 0, for a still camera; else keys at uniform Strata times over the time range the
    /// camera was loaded for ([`gltf_animation::camera_keys`]).
    pub keys: Vec<CameraKey>,
    pub projection: GltfProjection,
    /// The external buffers read for the camera's animation (none for a file without
    /// animations, whose buffers the camera does not need).
    pub files: Vec<PathBuf>,
}

/// A glTF camera's projection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GltfProjection {
    /// `yfov` in degrees (glTF gives radians); the aspect ratio is the film's.
    Perspective { yfov_degrees: f32 },
    /// The view's full height, `2 · ymag`.
    Orthographic { height: f32 },
}

/// Which camera: `name` (a `cameras[i].name`), else `index` (into `cameras`), else the first
/// camera a node of the scene places; over the default frame window ([`load_gltf_camera_at`]).
pub fn load_gltf_camera(
    path: &Path,
    name: Option<&str>,
    index: Option<usize>,
) -> Result<GltfCamera, GltfError> {
    load_gltf_camera_at(path, name, index, &Window::DEFAULT, &TimeRange::FULL)
}

/// The camera-to-world pose of a camera node's world transform `world`, as for a still camera:
/// its rotation and translation, its scale dropped (`None`: singular or not finite).
fn camera_pose(world: &Mat4) -> Option<gltf_animation::Pose> {
    let (_, rotation, position) = world.to_scale_rotation_translation();
    if !(rotation.is_finite() && position.is_finite()) || world.determinant().abs() < 1e-12 {
        return None;
    }
    Some((rotation.normalize(), position))
}

/// [`load_gltf_camera`] posed by the file's animations over the frame window `window`: a camera
/// whose node (or an ancestor) an animation moves over Strata's time range `range` (mapped to
/// seconds by `window`, as for mesh nodes in [`load_gltf_at`]) gets keys following its world
/// transform by [`gltf_animation::camera_keys`]'s rule; one still over the window has one key,
/// its pose at the start of `range`. A file without animations gives exactly what it gave
/// before animations were read (its buffers are not read).
pub fn load_gltf_camera_at(
    path: &Path,
    name: Option<&str>,
    index: Option<usize>,
    window: &Window,
    range: &TimeRange,
) -> Result<GltfCamera, GltfError> {
    let doc = read(path)?;
    let scene = shown_scene(&doc)?;
    let wanted = match (name, index) {
        (Some(n), _) => Some(
            doc.cameras()
                .find(|c| c.name() == Some(n))
                .ok_or_else(|| at("cameras", format!("no camera is named {n:?}")))?
                .index(),
        ),
        (None, Some(i)) if i >= doc.cameras().len() => {
            return Err(at(format!("cameras[{i}]"), format!("the file has {} cameras", doc.cameras().len())))
        }
        (None, i) => i,
    };
    let mut files = Vec::new();
    let animation = if doc.animations().len() == 0 {
        None
    } else {
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let buffers = buffers(&doc, &base, &mut files)?;
        Some(NodeAnimation::read(&doc, &buffers, window)?)
    };
    let mut found = None;
    walk_node_paths(&doc, &scene, |node, world, path| {
        if let Some(c) = node.camera().filter(|c| wanted.is_none_or(|w| w == c.index())) {
            let key = format!("nodes[{}] (cameras[{}])", node.index(), c.index());
            let keys = match animation.as_ref().filter(|a| a.moves(path)) {
                None => {
                    let (rotation, position) = camera_pose(&world)
                        .ok_or_else(|| at(&key, "the camera's node transform is singular or not finite"))?;
                    vec![CameraKey { time: 0.0, rotation, position }]
                }
                Some(a) => {
                    let times = gltf_animation::reference_times(range);
                    let poses = times
                        .iter()
                        .map(|&x| {
                            camera_pose(&a.world_at(path, window, x)).ok_or_else(|| {
                                at(
                                    &key,
                                    format!(
                                        "the animated transform is singular or not finite at {} s (a zero scale?)",
                                        window.seconds(x)
                                    ),
                                )
                            })
                        })
                        .collect::<Result<Vec<_>, _>>()?;
                    match gltf_animation::camera_keys(&times, &poses) {
                        Some(keys) => keys
                            .into_iter()
                            .map(|(time, (rotation, position))| CameraKey { time, rotation, position })
                            .collect(),
                        // Still over the window: its pose there.
                        None => vec![CameraKey { time: 0.0, rotation: poses[0].0, position: poses[0].1 }],
                    }
                }
            };
            let projection = match c.projection() {
                gltf::camera::Projection::Perspective(p) => {
                    let yfov_degrees = p.yfov().to_degrees();
                    if !(yfov_degrees > 0.0 && yfov_degrees < 180.0) {
                        return Err(at(
                            format!("cameras[{}].perspective.yfov", c.index()),
                            "must be in (0, π)",
                        ));
                    }
                    GltfProjection::Perspective { yfov_degrees }
                }
                gltf::camera::Projection::Orthographic(o) => {
                    if !(o.ymag() > 0.0 && o.ymag().is_finite()) {
                        return Err(at(
                            format!("cameras[{}].orthographic.ymag", c.index()),
                            "must be positive",
                        ));
                    }
                    GltfProjection::Orthographic { height: 2.0 * o.ymag() }
                }
            };
            found = Some(GltfCamera { keys, projection, files: std::mem::take(&mut files) });
            return Ok(false);
        }
        Ok(true)
    })?;
    found.ok_or_else(|| {
        at(
            format!("scenes[{}]", scene.index()),
            match wanted {
                Some(i) => format!("no node of the scene places cameras[{i}]"),
                None => "no node of the scene has a camera".into(),
            },
        )
    })
}

/// Watts per lumen at 555 nm: the photometric → radiometric factor for `KHR_lights_punctual`
/// (candela → W/sr, lux → W/m²), with the light's linear `color` taken as per-channel weights.
pub const LUMENS_PER_WATT: f32 = 683.0;

/// A `KHR_lights_punctual` light in world space, in Strata's radiometric units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GltfLight {
    /// Radiant intensity `color · intensity[cd] / 683` (W/sr).
    Point { position: Vec3, intensity: Vec3 },
    /// The same, within the cone around `axis` (the node's −z); half-angles in radians.
    Spot { position: Vec3, axis: Vec3, intensity: Vec3, inner: f32, outer: f32 },
    /// Irradiance `color · intensity[lux] / 683` (W/m²) at normal incidence, travelling along
    /// `travel` (the node's −z).
    Directional { travel: Vec3, irradiance: Vec3 },
}

/// Every `KHR_lights_punctual` light the nodes of the file's scene place (`range` is ignored:
/// the falloff stays inverse-square, as the extension allows), each at its node's pose at the
/// middle of the default frame window ([`load_gltf_lights_at`]).
pub fn load_gltf_lights(path: &Path) -> Result<Vec<GltfLight>, GltfError> {
    load_gltf_lights_at(path, &Window::DEFAULT)
}

/// [`load_gltf_lights`] over the frame window `window`: a light whose node (or an ancestor) is
/// animated takes the node's pose at the window's mid-time, `window.seconds(0.5)` (Strata's
/// lights do not move during the shutter, so a moving light is not motion-blurred); every
/// other light its node's fixed pose.
pub fn load_gltf_lights_at(path: &Path, window: &Window) -> Result<Vec<GltfLight>, GltfError> {
    let doc = read(path)?;
    let scene = shown_scene(&doc)?;
    let animation = if doc.animations().len() == 0 && window.animation.is_none() {
        None
    } else {
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let buffers = buffers(&doc, &base, &mut Vec::new())?;
        Some(NodeAnimation::read(&doc, &buffers, window)?)
    };
    let mut out = Vec::new();
    walk_node_paths(&doc, &scene, |node, world, path| {
        let world = match animation.as_ref().filter(|a| a.moves(path)) {
            Some(a) => a.world_at(path, window, 0.5),
            None => world,
        };
        if let Some(l) = node.light() {
            let key = format!("extensions.KHR_lights_punctual.lights[{}]", l.index());
            let power = Vec3::from(l.color()) * (l.intensity() / LUMENS_PER_WATT);
            if !power.is_finite() || power.min_element() < 0.0 {
                return Err(at(key, "color and intensity must be finite and not negative"));
            }
            let position = world.transform_point3(Vec3::ZERO);
            let axis = world.transform_vector3(Vec3::NEG_Z).try_normalize();
            let axis = || {
                axis.ok_or_else(|| {
                    at(format!("nodes[{}]", node.index()), "the light's node transform is singular")
                })
            };
            if !position.is_finite() {
                return Err(at(format!("nodes[{}]", node.index()), "the transform is not finite"));
            }
            out.push(match l.kind() {
                gltf::khr_lights_punctual::Kind::Point => GltfLight::Point { position, intensity: power },
                gltf::khr_lights_punctual::Kind::Directional => {
                    GltfLight::Directional { travel: axis()?, irradiance: power }
                }
                gltf::khr_lights_punctual::Kind::Spot { inner_cone_angle, outer_cone_angle } => {
                    // The extension asks for inner < outer; equal cones are read as a hard
                    // edge (Blender's exporter writes them for a spot of blend 0, and a TOML spot
                    // may have them too).
                    let half_pi = std::f32::consts::FRAC_PI_2;
                    if !(0.0 <= inner_cone_angle
                        && inner_cone_angle <= outer_cone_angle
                        && 0.0 < outer_cone_angle
                        && outer_cone_angle <= half_pi)
                    {
                        return Err(at(
                            format!("{key}.spot"),
                            "need 0 ≤ innerConeAngle ≤ outerConeAngle ≤ π/2 and outerConeAngle > 0",
                        ));
                    }
                    GltfLight::Spot {
                        position,
                        axis: axis()?,
                        intensity: power,
                        inner: inner_cone_angle,
                        outer: outer_cone_angle,
                    }
                }
            });
        }
        Ok(true)
    })?;
    Ok(out)
}
