//! Field kinds: how one field maps between a protobuf message and a core type, in both
//! directions. `to_core` checks what the proto cannot say (a required message is present, an
//! enum number is defined); `to_pb` cannot fail.

use super::*;

/// A message field the request needs (`q`, `axis`, `matrix`): absent is
/// `malformed_request` naming the field.
pub(super) mod required {
    use super::*;
    pub(in super::super) fn to_core<P, C: From<P>>(v: Option<P>, field: &str) -> Result<C> {
        super::super::required(v, field).map(C::from)
    }
    pub(in super::super) fn to_pb<C, P: From<C>>(v: C) -> Option<P> {
        Some(P::from(v))
    }
}

/// The same type on both sides (numbers, strings, packed doubles).
pub(super) mod same {
    use super::*;
    pub(in super::super) fn to_core<T>(v: T, _: &str) -> Result<T> {
        Ok(v)
    }
    pub(in super::super) fn to_pb<T>(v: T) -> T {
        v
    }
}

/// A repeated message field (`quaternions`, `a`, `b`).
pub(super) mod list {
    use super::*;
    pub(in super::super) fn to_core<P, C: From<P>>(v: Vec<P>, _: &str) -> Result<Vec<C>> {
        Ok(v.into_iter().map(C::from).collect())
    }
    pub(in super::super) fn to_pb<C, P: From<C>>(v: Vec<C>) -> Vec<P> {
        v.into_iter().map(P::from).collect()
    }
}

/// `spline`'s `order`, 0 when absent; beyond a byte is `malformed_request` (the operation
/// refuses 3 to 255 itself, with the JSON door's message).
pub(super) mod order {
    use super::*;
    pub(in super::super) fn to_core(v: Option<u32>, field: &str) -> Result<u8> {
        let v = v.unwrap_or(0);
        u8::try_from(v).map_err(|_| {
            Error::new(ErrorCode::MalformedRequest, format!("order is 0, 1 or 2, not {v}"))
                .at(field)
        })
    }
    pub(in super::super) fn to_pb(v: u8) -> Option<u32> {
        Some(u32::from(v))
    }
}

/// An optional message field (`sensitivity`): absent stays absent.
pub(super) mod maybe {
    use super::*;
    pub(in super::super) fn to_core<P, C: From<P>>(v: Option<P>, _: &str) -> Result<Option<C>> {
        Ok(v.map(C::from))
    }
    pub(in super::super) fn to_pb<C, P: From<C>>(v: Option<C>) -> Option<P> {
        v.map(P::from)
    }
}

/// An option that defaults to false (`degrees`, `orthonormalize`).
pub(super) mod off {
    use super::*;
    pub(in super::super) fn to_core(v: Option<bool>, _: &str) -> Result<bool> {
        Ok(v.unwrap_or(false))
    }
    pub(in super::super) fn to_pb(v: bool) -> Option<bool> {
        Some(v)
    }
}

/// An option that defaults to true (`shortest`: the contract's shortest path).
pub(super) mod on {
    use super::*;
    pub(in super::super) fn to_core(v: Option<bool>, _: &str) -> Result<bool> {
        Ok(v.unwrap_or(true))
    }
    pub(in super::super) fn to_pb(v: bool) -> Option<bool> {
        Some(v)
    }
}

/// `random`'s `count`, 1 when absent.
pub(super) mod count {
    use super::*;
    pub(in super::super) fn to_core(v: Option<u64>, _: &str) -> Result<u64> {
        Ok(v.unwrap_or(1))
    }
    pub(in super::super) fn to_pb(v: u64) -> Option<u64> {
        Some(v)
    }
}

/// Weights: proto3 cannot tell an empty repeated field from an absent one, so empty means
/// absent (all 1).
pub(super) mod weights {
    use super::*;
    pub(in super::super) fn to_core(v: Vec<f64>, _: &str) -> Result<Option<Vec<f64>>> {
        Ok(if v.is_empty() { None } else { Some(v) })
    }
    pub(in super::super) fn to_pb(v: Option<Vec<f64>>) -> Vec<f64> {
        v.unwrap_or_default()
    }
}

/// A batch `layout`; `LAYOUT_UNSPECIFIED` is wxyz.
pub(super) mod layout {
    use super::*;
    pub(in super::super) fn to_core(v: i32, field: &str) -> Result<WireLayout> {
        super::super::layout(v, field)
    }
    pub(in super::super) fn to_pb(v: WireLayout) -> i32 {
        pb::Layout::from(v).into()
    }
}

/// `to_layout`: absent means the input's layout.
pub(super) mod maybe_layout {
    use super::*;
    pub(in super::super) fn to_core(v: Option<i32>, field: &str) -> Result<Option<WireLayout>> {
        v.map(|l| super::super::layout(l, field)).transpose()
    }
    pub(in super::super) fn to_pb(v: Option<WireLayout>) -> Option<i32> {
        v.map(|l| pb::Layout::from(l).into())
    }
}

/// A batch representation; `REPRESENTATION_UNSPECIFIED` is refused.
pub(super) mod representation {
    use super::*;
    pub(in super::super) fn to_core(v: i32, field: &str) -> Result<RepresentationName> {
        super::super::representation(v, field)
    }
    pub(in super::super) fn to_pb(v: RepresentationName) -> i32 {
        pb::Representation::from(v).into()
    }
}

/// Davenport `axes`: exactly three `Vector3`s, as the JSON door's 3×3 array; another
/// count is `malformed_request`, as a JSON array of the wrong length is.
pub(super) mod axes {
    use super::*;
    pub(in super::super) fn to_core(v: Vec<pb::Vector3>, field: &str) -> Result<Mat3> {
        let n = v.len();
        let rows: Vec<Vec3> = v.into_iter().map(Vec3::from).collect();
        <[Vec3; 3]>::try_from(rows).map_err(|_| {
            Error::new(ErrorCode::MalformedRequest, format!("{n} axes in `{field}`, not 3"))
                .at(field)
        })
    }
    pub(in super::super) fn to_pb(v: Mat3) -> Vec<pb::Vector3> {
        v.into_iter().map(pb::Vector3::from).collect()
    }
}

/// An angular-velocity `frame`; `FRAME_UNSPECIFIED` is body.
pub(super) mod frame {
    use super::*;
    pub(in super::super) fn to_core(v: i32, field: &str) -> Result<WireFrame> {
        super::super::frame(v, field)
    }
    pub(in super::super) fn to_pb(v: WireFrame) -> i32 {
        pb::Frame::from(v).into()
    }
}

/// Item indices (`gimbal_lock`): u64 on the wire.
pub(super) mod indices {
    use super::*;
    pub(in super::super) fn to_core(v: Vec<u64>, field: &str) -> Result<Vec<usize>> {
        v.into_iter()
            .map(|i| {
                usize::try_from(i).map_err(|_| {
                    Error::new(ErrorCode::MalformedRequest, format!("index {i} in `{field}`"))
                        .at(field)
                })
            })
            .collect()
    }
    pub(in super::super) fn to_pb(v: Vec<usize>) -> Vec<u64> {
        v.into_iter().map(|i| i as u64).collect()
    }
}
