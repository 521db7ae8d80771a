//! Binary glTF 2.0 (`.glb`) writing: a [`GlbBuilder`] that appends typed data to one BIN buffer
//! (one bufferView and one accessor per call) and then wraps a caller-built JSON document and
//! the buffer into the GLB container; [`verify`] reads the bytes back with the `gltf` crate.
//!
//! What the glTF 2.0 specification asks of a writer, and this one does:
//! * every bufferView starts on a 4-byte boundary of the buffer (§3.6.2.4 "Data Alignment"), so
//!   every accessor (byte offset 0 in its view) is aligned to its component size;
//! * vertex attributes whose element is not a multiple of 4 bytes are padded per element and
//!   get a `byteStride` (§3.6.2.4); index and sparse data are tightly packed;
//! * `POSITION` accessors need `min`/`max` (§3.7.2.1): [`AccessorOptions::bounds`] computes them
//!   from the data (for sparse accessors from the effective values, zeros included);
//! * the container (§4.4 "Binary glTF Layout"): a 12-byte header (`glTF`, version 2, total
//!   length), the JSON chunk padded with spaces (0x20) to 4 bytes, then the BIN chunk padded
//!   with zeros; no BIN chunk when there is no binary data.
//!
//! Output is deterministic: the JSON keeps the caller's key order (serde_json's
//! `preserve_order`), floats are written by serde_json's shortest round-trip formatting, and
//! `f32` bounds are widened exactly to `f64`, so they equal the stored values bit for bit.

use gltf::buffer::Source;
use serde_json::{Map, Value, json};

/// Why a document could not be written (or, for [`verify`], read back).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum GlbError {
    /// An accessor needs at least one element (glTF: `count` ≥ 1).
    #[error("an accessor needs at least one element")]
    EmptyAccessor,
    /// Sparse data that glTF does not allow (indices not strictly increasing, out of range, or
    /// a different number of indices and values).
    #[error("sparse accessor: {0}")]
    Sparse(String),
    /// The document is not a JSON object, or already has the arrays the builder writes.
    #[error("document: {0}")]
    Document(String),
    /// The container would not fit the 32-bit length fields of GLB.
    #[error("the GLB would be larger than 4 GiB")]
    TooLarge,
    /// [`verify`]: the bytes are not a readable GLB.
    #[error("not a readable glTF binary: {0}")]
    Invalid(String),
}

/// `bufferView.target` (glTF §5.11.5): what the GPU binds the data as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BufferTarget {
    /// `ARRAY_BUFFER` (34962): vertex attributes.
    Vertices,
    /// `ELEMENT_ARRAY_BUFFER` (34963): triangle indices.
    Indices,
}

impl BufferTarget {
    fn code(self) -> u32 {
        match self {
            BufferTarget::Vertices => 34962,
            BufferTarget::Indices => 34963,
        }
    }
}

/// One component of an accessor element: `f32`, `u8`, `i8`, `u16`, `i16` or `u32`
/// (glTF §3.6.2.2 `componentType`).
pub trait Component: Copy {
    /// The `componentType` code.
    const COMPONENT_TYPE: u32;
    /// Size in bytes.
    const SIZE: usize;
    /// Appends the little-endian bytes.
    fn put(self, out: &mut Vec<u8>);
    /// The value as JSON for `min`/`max` (floats widened exactly).
    fn json(self) -> Value;
    /// The value for comparisons.
    fn as_f64(self) -> f64;
    /// Zero (the value of a sparse accessor where no index names an element).
    fn zero() -> Self;
}

macro_rules! component {
    ($t:ty, $code:expr) => {
        impl Component for $t {
            const COMPONENT_TYPE: u32 = $code;
            const SIZE: usize = std::mem::size_of::<$t>();
            fn put(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
            fn json(self) -> Value {
                json!(self)
            }
            fn as_f64(self) -> f64 {
                f64::from(self)
            }
            fn zero() -> Self {
                0 as $t
            }
        }
    };
}

component!(i8, 5120);
component!(u8, 5121);
component!(i16, 5122);
component!(u16, 5123);
component!(u32, 5125);
component!(f32, 5126);

/// An accessor element: a scalar, a vector of 2–4 components or a 4×4 matrix (16 components,
/// column-major) (glTF §3.6.2.2 `type`).
pub trait Element: Copy {
    /// The component type.
    type C: Component;
    /// `"SCALAR"`, `"VEC2"`, `"VEC3"`, `"VEC4"` or `"MAT4"`.
    const TYPE: &'static str;
    /// The components in order.
    fn components(&self) -> &[Self::C];
    /// The zero element.
    fn zero() -> Self;
}

macro_rules! scalar_element {
    ($($t:ty),*) => {$(
        impl Element for $t {
            type C = $t;
            const TYPE: &'static str = "SCALAR";
            fn components(&self) -> &[$t] {
                std::slice::from_ref(self)
            }
            fn zero() -> Self {
                <$t as Component>::zero()
            }
        }
    )*};
}

scalar_element!(i8, u8, i16, u16, u32, f32);

macro_rules! array_element {
    ($n:expr, $name:expr) => {
        impl<T: Component> Element for [T; $n] {
            type C = T;
            const TYPE: &'static str = $name;
            fn components(&self) -> &[T] {
                self
            }
            fn zero() -> Self {
                [T::zero(); $n]
            }
        }
    };
}

array_element!(2, "VEC2");
array_element!(3, "VEC3");
array_element!(4, "VEC4");
array_element!(16, "MAT4");

/// How an accessor is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct AccessorOptions {
    /// The bufferView's `target`, when the data is GPU vertex or index data.
    pub target: Option<BufferTarget>,
    /// Write `min` and `max` (required on `POSITION`, including morph-target positions).
    pub bounds: bool,
}

impl AccessorOptions {
    /// Vertex attribute data (`ARRAY_BUFFER`), with or without bounds.
    pub fn vertices(bounds: bool) -> Self {
        AccessorOptions {
            target: Some(BufferTarget::Vertices),
            bounds,
        }
    }

    /// Triangle indices (`ELEMENT_ARRAY_BUFFER`).
    pub fn indices() -> Self {
        AccessorOptions {
            target: Some(BufferTarget::Indices),
            bounds: false,
        }
    }

    /// Data that is not bound as a GPU buffer (inverse bind matrices, animation samplers).
    pub fn plain() -> Self {
        AccessorOptions::default()
    }
}

/// Collects the binary data of a glTF asset; see the module documentation.
#[derive(Debug, Default)]
pub struct GlbBuilder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl GlbBuilder {
    /// An empty buffer.
    pub fn new() -> Self {
        Self::default()
    }

    /// Bytes in the BIN buffer so far.
    pub fn bin_len(&self) -> usize {
        self.bin.len()
    }

    fn align(&mut self) {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
    }

    /// Appends raw bytes as one bufferView (starting on a 4-byte boundary) and returns its
    /// index; `stride` becomes `byteStride`.
    pub fn push_view(
        &mut self,
        bytes: &[u8],
        target: Option<BufferTarget>,
        stride: Option<usize>,
    ) -> usize {
        self.align();
        let mut view = Map::new();
        view.insert("buffer".into(), json!(0));
        view.insert("byteOffset".into(), json!(self.bin.len()));
        view.insert("byteLength".into(), json!(bytes.len()));
        if let Some(s) = stride {
            view.insert("byteStride".into(), json!(s));
        }
        if let Some(t) = target {
            view.insert("target".into(), json!(t.code()));
        }
        self.bin.extend_from_slice(bytes);
        self.views.push(Value::Object(view));
        self.views.len() - 1
    }

    /// Appends `data` as one bufferView and one accessor; returns the accessor index.
    pub fn push_accessor<E: Element>(
        &mut self,
        data: &[E],
        options: AccessorOptions,
    ) -> Result<usize, GlbError> {
        if data.is_empty() {
            return Err(GlbError::EmptyAccessor);
        }
        let size = std::mem::size_of_val(data[0].components());
        // Vertex attributes start every element on a 4-byte boundary (glTF §3.6.2.4).
        let padded = if options.target == Some(BufferTarget::Vertices) {
            size.next_multiple_of(4)
        } else {
            size
        };
        let mut bytes = Vec::with_capacity(padded * data.len());
        for e in data {
            for &c in e.components() {
                c.put(&mut bytes);
            }
            bytes.resize(bytes.len() + (padded - size), 0);
        }
        let stride = (padded != size).then_some(padded);
        let view = self.push_view(&bytes, options.target, stride);
        let mut acc = accessor_head::<E>(Some(view), data.len());
        if options.bounds {
            insert_bounds(&mut acc, data.iter().copied());
        }
        self.accessors.push(Value::Object(acc));
        Ok(self.accessors.len() - 1)
    }

    /// Appends a sparse accessor of `count` elements without a bufferView: zero everywhere
    /// except at `indices` (strictly increasing, below `count`), which take `values` (glTF
    /// §3.6.2.3). Morph targets that move a few vertices of a large mesh are the use. Returns
    /// the accessor index.
    pub fn push_sparse_accessor<E: Element>(
        &mut self,
        count: usize,
        indices: &[u32],
        values: &[E],
        options: AccessorOptions,
    ) -> Result<usize, GlbError> {
        if count == 0 {
            return Err(GlbError::EmptyAccessor);
        }
        if indices.is_empty() || indices.len() != values.len() {
            return Err(GlbError::Sparse(format!(
                "{} indices for {} values (need the same number, at least one)",
                indices.len(),
                values.len()
            )));
        }
        if indices.windows(2).any(|w| w[0] >= w[1]) {
            return Err(GlbError::Sparse("indices not strictly increasing".into()));
        }
        if let Some(&last) = indices.last()
            && last as usize >= count
        {
            return Err(GlbError::Sparse(format!(
                "index {last} outside the {count} elements"
            )));
        }
        let mut index_bytes = Vec::new();
        let index_type = if count <= 1 << 16 {
            for &i in indices {
                (i as u16).put(&mut index_bytes);
            }
            u16::COMPONENT_TYPE
        } else {
            for &i in indices {
                i.put(&mut index_bytes);
            }
            u32::COMPONENT_TYPE
        };
        let index_view = self.push_view(&index_bytes, None, None);
        let mut value_bytes = Vec::new();
        for e in values {
            for &c in e.components() {
                c.put(&mut value_bytes);
            }
        }
        let value_view = self.push_view(&value_bytes, None, None);
        let mut acc = accessor_head::<E>(None, count);
        if options.bounds {
            let zeros = (indices.len() < count).then(E::zero);
            insert_bounds(&mut acc, values.iter().copied().chain(zeros));
        }
        acc.insert(
            "sparse".into(),
            json!({
                "count": indices.len(),
                "indices": {"bufferView": index_view, "componentType": index_type},
                "values": {"bufferView": value_view},
            }),
        );
        self.accessors.push(Value::Object(acc));
        Ok(self.accessors.len() - 1)
    }

    /// Adds `buffers`, `bufferViews` and `accessors` to `document` (a JSON object that must not
    /// have them yet) and returns the `.glb` bytes.
    pub fn finish(self, document: Value) -> Result<Vec<u8>, GlbError> {
        let Value::Object(mut doc) = document else {
            return Err(GlbError::Document("not a JSON object".into()));
        };
        for key in ["buffers", "bufferViews", "accessors"] {
            if doc.contains_key(key) {
                return Err(GlbError::Document(format!(
                    "`{key}` is written by the builder"
                )));
            }
        }
        if !self.bin.is_empty() {
            doc.insert("buffers".into(), json!([{ "byteLength": self.bin.len() }]));
            doc.insert("bufferViews".into(), Value::Array(self.views));
        }
        if !self.accessors.is_empty() {
            doc.insert("accessors".into(), Value::Array(self.accessors));
        }
        let json = serde_json::to_vec(&Value::Object(doc))
            .map_err(|e| GlbError::Document(e.to_string()))?;
        container(&json, &self.bin)
    }
}

/// `bufferView`, `componentType`, `count` and `type` of an accessor of `count` elements of `E`.
fn accessor_head<E: Element>(view: Option<usize>, count: usize) -> Map<String, Value> {
    let mut acc = Map::new();
    if let Some(v) = view {
        acc.insert("bufferView".into(), json!(v));
    }
    acc.insert("componentType".into(), json!(E::C::COMPONENT_TYPE));
    acc.insert("count".into(), json!(count));
    acc.insert("type".into(), json!(E::TYPE));
    acc
}

/// Per-component `min` and `max` of the elements.
fn insert_bounds<E: Element>(acc: &mut Map<String, Value>, data: impl Iterator<Item = E>) {
    let mut lo: Vec<E::C> = Vec::new();
    let mut hi: Vec<E::C> = Vec::new();
    for e in data {
        let c = e.components();
        if lo.is_empty() {
            lo = c.to_vec();
            hi = c.to_vec();
            continue;
        }
        for (k, &v) in c.iter().enumerate() {
            if v.as_f64() < lo[k].as_f64() {
                lo[k] = v;
            }
            if v.as_f64() > hi[k].as_f64() {
                hi[k] = v;
            }
        }
    }
    acc.insert("min".into(), lo.into_iter().map(Component::json).collect());
    acc.insert("max".into(), hi.into_iter().map(Component::json).collect());
}

/// The GLB container around a JSON document and its binary buffer (glTF §4.4): header, JSON
/// chunk padded with spaces, BIN chunk (omitted when `bin` is empty) padded with zeros.
pub fn container(json: &[u8], bin: &[u8]) -> Result<Vec<u8>, GlbError> {
    let json_len = json.len().next_multiple_of(4);
    let bin_len = bin.len().next_multiple_of(4);
    let total = 12 + 8 + json_len + if bin.is_empty() { 0 } else { 8 + bin_len };
    let total32 = u32::try_from(total).map_err(|_| GlbError::TooLarge)?;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total32.to_le_bytes());
    out.extend_from_slice(&(json_len as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(json);
    out.resize(out.len() + (json_len - json.len()), b' ');
    if !bin.is_empty() {
        out.extend_from_slice(&(bin_len as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(bin);
        out.resize(out.len() + (bin_len - bin.len()), 0);
    }
    Ok(out)
}

/// What [`verify`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GlbSummary {
    pub nodes: usize,
    pub meshes: usize,
    pub primitives: usize,
    pub accessors: usize,
    pub skins: usize,
    /// Morph targets summed over all primitives.
    pub morph_targets: usize,
    /// Length of the BIN chunk.
    pub bin_bytes: usize,
}

/// Reads a `.glb` back with the `gltf` crate (which validates the JSON and its references),
/// checks that every bufferView and accessor lies inside the BIN chunk, and reads every
/// primitive's attributes, indices and morph targets and every skin's inverse bind matrices.
/// Like the FBA encoder's check by decoding, this is the writer's proof that readers can use
/// what it wrote.
pub fn verify(bytes: &[u8]) -> Result<GlbSummary, GlbError> {
    let g = gltf::Gltf::from_slice(bytes).map_err(|e| GlbError::Invalid(e.to_string()))?;
    let blob: &[u8] = g.blob.as_deref().unwrap_or(&[]);
    check_buffers(&g, blob)?;
    check_accessors(&g)?;
    let mut summary = GlbSummary {
        nodes: g.nodes().len(),
        meshes: g.meshes().len(),
        primitives: 0,
        accessors: g.accessors().len(),
        skins: g.skins().len(),
        morph_targets: 0,
        bin_bytes: blob.len(),
    };
    read_primitives(&g, blob, &mut summary)?;
    read_skins(&g, blob)?;
    Ok(summary)
}

/// Checks that every buffer is the BIN chunk (and fits in it) and every bufferView lies inside
/// its buffer.
fn check_buffers(g: &gltf::Gltf, blob: &[u8]) -> Result<(), GlbError> {
    for b in g.buffers() {
        match b.source() {
            Source::Bin if b.length() <= blob.len() => {}
            Source::Bin => {
                return Err(GlbError::Invalid(format!(
                    "buffer {} is {} bytes, the BIN chunk {}",
                    b.index(),
                    b.length(),
                    blob.len()
                )));
            }
            Source::Uri(_) => {
                return Err(GlbError::Invalid(format!(
                    "buffer {} is external",
                    b.index()
                )));
            }
        }
    }
    for v in g.views() {
        if v.offset() + v.length() > v.buffer().length() {
            return Err(GlbError::Invalid(format!(
                "bufferView {} ends outside its buffer",
                v.index()
            )));
        }
    }
    Ok(())
}

/// Checks that every accessor holds something and lies inside its view (a sparse one's indices
/// and values inside theirs).
fn check_accessors(g: &gltf::Gltf) -> Result<(), GlbError> {
    for a in g.accessors() {
        if a.count() == 0 {
            return Err(GlbError::Invalid(format!(
                "accessor {} is empty",
                a.index()
            )));
        }
        if let Some(v) = a.view() {
            let stride = v.stride().unwrap_or(a.size());
            let end = a.offset() + stride * (a.count() - 1) + a.size();
            if end > v.length() {
                return Err(GlbError::Invalid(format!(
                    "accessor {} ends outside its view",
                    a.index()
                )));
            }
        }
        if let Some(s) = a.sparse() {
            let iv = s.indices().view();
            let vv = s.values().view();
            let isize = s.indices().index_type().size();
            if s.indices().offset() + s.count() * isize > iv.length()
                || s.values().offset() + s.count() * a.size() > vv.length()
            {
                return Err(GlbError::Invalid(format!(
                    "sparse accessor {} ends outside its views",
                    a.index()
                )));
            }
        }
    }
    Ok(())
}

/// The buffer lookup of a GLB for the `gltf` readers: the BIN chunk, nothing external.
fn bin_chunk<'a>(blob: &'a [u8]) -> impl Clone + Fn(gltf::Buffer<'_>) -> Option<&'a [u8]> {
    move |b| match b.source() {
        Source::Bin => Some(blob),
        Source::Uri(_) => None,
    }
}

/// Reads every primitive's positions, indices (each inside its vertices) and morph targets
/// (each as long as the positions), counting them in `summary`.
fn read_primitives(g: &gltf::Gltf, blob: &[u8], summary: &mut GlbSummary) -> Result<(), GlbError> {
    for m in g.meshes() {
        for p in m.primitives() {
            summary.primitives += 1;
            let r = p.reader(bin_chunk(blob));
            let n = r
                .read_positions()
                .ok_or_else(|| {
                    GlbError::Invalid(format!(
                        "mesh {} has a primitive without POSITION",
                        m.index()
                    ))
                })?
                .count();
            if let Some(ix) = r.read_indices()
                && let Some(i) = ix.into_u32().find(|&i| i as usize >= n)
            {
                return Err(GlbError::Invalid(format!(
                    "mesh {}: index {i} outside {n} vertices",
                    m.index()
                )));
            }
            for (pos, _, _) in r.read_morph_targets() {
                summary.morph_targets += 1;
                if pos.is_some_and(|d| d.count() != n) {
                    return Err(GlbError::Invalid(format!(
                        "mesh {}: a morph target's length differs",
                        m.index()
                    )));
                }
            }
        }
    }
    Ok(())
}

/// Reads every skin's inverse bind matrices: one for each joint at least.
fn read_skins(g: &gltf::Gltf, blob: &[u8]) -> Result<(), GlbError> {
    for s in g.skins() {
        if let Some(ibm) = s.reader(bin_chunk(blob)).read_inverse_bind_matrices()
            && ibm.count() < s.joints().len()
        {
            return Err(GlbError::Invalid(format!(
                "skin {} lacks inverse bind matrices",
                s.index()
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A triangle with normals, indices and one sparse morph target.
    fn triangle() -> Vec<u8> {
        let mut b = GlbBuilder::new();
        let pos = b
            .push_accessor(
                &[[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.1, -2.5]],
                AccessorOptions::vertices(true),
            )
            .unwrap();
        let joints = b
            .push_accessor(
                &[[0u8, 0, 0], [1, 0, 0], [2, 0, 0]],
                AccessorOptions::vertices(false),
            )
            .unwrap();
        let idx = b
            .push_accessor(&[0u16, 1, 2], AccessorOptions::indices())
            .unwrap();
        let morph = b
            .push_sparse_accessor(
                3,
                &[2],
                &[[0.0f32, 0.5, 0.0]],
                AccessorOptions {
                    target: None,
                    bounds: true,
                },
            )
            .unwrap();
        let doc = json!({
            "asset": {"version": "2.0", "generator": "glb.rs test"},
            "scene": 0,
            "scenes": [{"nodes": [0]}],
            "nodes": [{"mesh": 0, "name": "tri"}],
            "meshes": [{"primitives": [{
                "attributes": {"POSITION": pos, "_JOINTISH": joints},
                "indices": idx,
                "targets": [{"POSITION": morph}],
            }], "extras": {"targetNames": ["up"]}}],
        });
        b.finish(doc).unwrap()
    }

    #[test]
    fn container_layout_and_padding() {
        let glb = triangle();
        assert_eq!(&glb[0..4], b"glTF");
        assert_eq!(u32::from_le_bytes(glb[4..8].try_into().unwrap()), 2);
        assert_eq!(
            u32::from_le_bytes(glb[8..12].try_into().unwrap()) as usize,
            glb.len()
        );
        let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
        assert_eq!(&glb[16..20], b"JSON");
        assert_eq!(json_len % 4, 0);
        let json = &glb[20..20 + json_len];
        let text = std::str::from_utf8(json).unwrap();
        let end = text.rfind('}').unwrap() + 1;
        assert!(text[end..].bytes().all(|b| b == b' '));
        let bin_at = 20 + json_len;
        let bin_len = u32::from_le_bytes(glb[bin_at..bin_at + 4].try_into().unwrap()) as usize;
        assert_eq!(&glb[bin_at + 4..bin_at + 8], b"BIN\0");
        assert_eq!(bin_len % 4, 0);
        assert_eq!(bin_at + 8 + bin_len, glb.len());
        // The JSON is valid, with the views aligned and the u8 VEC3 attribute strided.
        let v: Value = serde_json::from_slice(json).unwrap();
        for view in v["bufferViews"].as_array().unwrap() {
            assert_eq!(view["byteOffset"].as_u64().unwrap() % 4, 0);
        }
        assert_eq!(v["bufferViews"][1]["byteStride"], 4);
        assert!(v["buffers"][0]["byteLength"].as_u64().unwrap() as usize <= bin_len);
    }

    #[test]
    fn reads_back_with_the_gltf_crate() {
        let glb = triangle();
        let summary = verify(&glb).unwrap();
        assert_eq!(summary.meshes, 1);
        assert_eq!(summary.morph_targets, 1);
        let g = gltf::Gltf::from_slice(&glb).unwrap();
        let blob = g.blob.as_deref().unwrap();
        let prim = g.meshes().next().unwrap().primitives().next().unwrap();
        let r = prim.reader(|_| Some(blob));
        let pos: Vec<[f32; 3]> = r.read_positions().unwrap().collect();
        assert_eq!(
            pos,
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.1, -2.5]]
        );
        let ix: Vec<u32> = r.read_indices().unwrap().into_u32().collect();
        assert_eq!(ix, vec![0, 1, 2]);
        let acc = prim.get(&gltf::Semantic::Positions).unwrap();
        assert_eq!(acc.min().unwrap(), json!([0.0, 0.0, -2.5]));
        assert_eq!(acc.max().unwrap()[1].as_f64().unwrap() as f32, 0.1f32);
        let (d, _, _) = r.read_morph_targets().next().unwrap();
        let d: Vec<[f32; 3]> = d.unwrap().collect();
        assert_eq!(d, vec![[0.0; 3], [0.0; 3], [0.0, 0.5, 0.0]]);
        let t = &g.document.meshes().next().unwrap();
        let extras: Value = serde_json::from_str(t.extras().as_ref().unwrap().get()).unwrap();
        assert_eq!(extras["targetNames"][0], "up");
    }

    #[test]
    fn same_bytes_every_time() {
        assert_eq!(triangle(), triangle());
    }

    #[test]
    fn refuses_what_gltf_forbids() {
        let mut b = GlbBuilder::new();
        assert_eq!(
            b.push_accessor::<f32>(&[], AccessorOptions::plain()),
            Err(GlbError::EmptyAccessor)
        );
        let unsorted = b.push_sparse_accessor(4, &[2, 1], &[1.0f32, 2.0], AccessorOptions::plain());
        assert!(matches!(unsorted, Err(GlbError::Sparse(_))));
        let outside = b.push_sparse_accessor(2, &[2], &[1.0f32], AccessorOptions::plain());
        assert!(matches!(outside, Err(GlbError::Sparse(_))));
        assert!(matches!(b.finish(json!([])), Err(GlbError::Document(_))));
        let b = GlbBuilder::new();
        assert!(matches!(
            b.finish(json!({"accessors": []})),
            Err(GlbError::Document(_))
        ));
    }

    #[test]
    fn no_bin_chunk_without_data() {
        let glb = GlbBuilder::new()
            .finish(json!({"asset": {"version": "2.0"}}))
            .unwrap();
        let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
        assert_eq!(glb.len(), 20 + json_len);
        assert!(verify(&glb).is_ok());
        assert!(verify(b"glTF not really").is_err());
    }
}
