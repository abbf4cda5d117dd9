//! Named f32 tensors to safetensors bytes and back, with the checks a snapshot's weights get:
//! exactly the tensors the spec calls for, each of the right shape, f32 and finite.

use std::collections::{BTreeMap, HashMap};

use candle_core::{Device, Tensor};
use candle_nn::VarMap;
use safetensors::{Dtype, SafeTensors};

use crate::error::NetError;

/// One parsed tensor: shape and row-major f32 data.
#[derive(Debug, Clone, PartialEq)]
pub struct F32Tensor {
    /// Dimensions, outermost first.
    pub shape: Vec<usize>,
    /// Row-major values.
    pub data: Vec<f32>,
}

/// safetensors bytes of `tensors` (f32 CPU tensors), in the crate's deterministic order (by
/// name within a dtype), so equal maps give equal bytes.
pub fn tensors_to_bytes(tensors: &[(String, Tensor)]) -> Result<Vec<u8>, NetError> {
    for (_, t) in tensors {
        if !matches!(t.device(), Device::Cpu) || t.dtype() != candle_core::DType::F32 {
            return Err(NetError::Candle {
                context: "serializing weights",
                source: Box::new(candle_core::Error::Msg(format!(
                    "only f32 CPU tensors are serialized, got {:?} on {:?}",
                    t.dtype(),
                    t.device().location()
                ))),
            });
        }
    }
    // `View for &Tensor` copies the data out; for f32 CPU tensors that cannot fail.
    let views = tensors.iter().map(|(name, t)| (name.as_str(), t));
    safetensors::serialize(views, None).map_err(NetError::Safetensors)
}

/// safetensors bytes of every variable of `varmap`.
pub fn varmap_to_bytes(varmap: &VarMap) -> Result<Vec<u8>, NetError> {
    let tensors: Vec<(String, Tensor)> = {
        let data = varmap.data().lock().unwrap_or_else(|e| e.into_inner());
        data.iter()
            .map(|(k, v)| (k.clone(), v.as_tensor().clone()))
            .collect()
    };
    tensors_to_bytes(&tensors)
}

/// Every tensor of a safetensors buffer, by name; any dtype but F32 is refused.
pub fn parse_f32_tensors(bytes: &[u8]) -> Result<BTreeMap<String, F32Tensor>, NetError> {
    let st = SafeTensors::deserialize(bytes).map_err(NetError::Safetensors)?;
    let mut out = BTreeMap::new();
    for (name, view) in st.iter() {
        if view.dtype() != Dtype::F32 {
            return Err(NetError::DType {
                name: name.to_string(),
                got: view.dtype().to_string(),
            });
        }
        // The deserializer has checked that the byte length matches shape × 4.
        let data = view
            .data()
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        out.insert(
            name.to_string(),
            F32Tensor {
                shape: view.shape().to_vec(),
                data,
            },
        );
    }
    Ok(out)
}

/// Parses `bytes` and checks them against `expected` (`(name, shape)`, as from
/// [`NetSpec::policy_tensors`](trgail_proto::NetSpec::policy_tensors)): every expected tensor present
/// with that shape, nothing else, every value finite. Returns the tensors by name.
pub fn load_checked(
    bytes: &[u8],
    expected: &[(String, Vec<usize>)],
) -> Result<BTreeMap<String, F32Tensor>, NetError> {
    let tensors = parse_f32_tensors(bytes)?;
    check_tensors(&tensors, expected)?;
    Ok(tensors)
}

/// The checks of [`load_checked`] on tensors already parsed: every expected tensor present
/// with its shape, nothing else, every value finite. For a caller that tries more than one
/// schema on the same bytes.
pub(crate) fn check_tensors(
    tensors: &BTreeMap<String, F32Tensor>,
    expected: &[(String, Vec<usize>)],
) -> Result<(), NetError> {
    for (name, shape) in expected {
        let t = tensors
            .get(name)
            .ok_or_else(|| NetError::MissingTensor { name: name.clone() })?;
        if &t.shape != shape {
            return Err(NetError::Shape {
                name: name.clone(),
                got: t.shape.clone(),
                expected: shape.clone(),
            });
        }
        if let Some((index, &value)) = t.data.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(NetError::NonFinite {
                name: name.clone(),
                index,
                value,
            });
        }
    }
    if let Some(name) = tensors
        .keys()
        .find(|k| !expected.iter().any(|(n, _)| n == *k))
    {
        return Err(NetError::UnexpectedTensor { name: name.clone() });
    }
    Ok(())
}

/// candle CPU tensors of parsed tensors, for a [`VarBuilder::from_tensors`](candle_nn::VarBuilder::from_tensors).
pub fn to_candle(
    tensors: &BTreeMap<String, F32Tensor>,
) -> Result<HashMap<String, Tensor>, NetError> {
    tensors
        .iter()
        .map(|(name, t)| {
            Tensor::from_slice(&t.data, t.shape.as_slice(), &Device::Cpu)
                .map(|tensor| (name.clone(), tensor))
                .map_err(NetError::candle("building a tensor from weights"))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Vec<(String, Tensor)> {
        let a =
            Tensor::from_slice(&[1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0], (2, 3), &Device::Cpu).unwrap();
        let b = Tensor::from_slice(&[-0.5f32], 1, &Device::Cpu).unwrap();
        vec![("x.a".to_string(), a), ("x.b".to_string(), b)]
    }

    fn expected() -> Vec<(String, Vec<usize>)> {
        vec![("x.a".into(), vec![2, 3]), ("x.b".into(), vec![1])]
    }

    #[test]
    fn roundtrip_and_checks() {
        let bytes = tensors_to_bytes(&sample()).unwrap();
        let back = load_checked(&bytes, &expected()).unwrap();
        assert_eq!(back["x.a"].data, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(back["x.b"].shape, [1]);
        // Deterministic bytes whatever the input order.
        let mut rev = sample();
        rev.reverse();
        assert_eq!(tensors_to_bytes(&rev).unwrap(), bytes);

        let mut want = expected();
        want[0].1 = vec![3, 2];
        assert!(
            matches!(load_checked(&bytes, &want), Err(NetError::Shape { name, .. }) if name == "x.a")
        );
        want = expected();
        want.push(("x.c".into(), vec![1]));
        assert!(
            matches!(load_checked(&bytes, &want), Err(NetError::MissingTensor { name }) if name == "x.c")
        );
        want = expected();
        want.pop();
        assert!(
            matches!(load_checked(&bytes, &want), Err(NetError::UnexpectedTensor { name }) if name == "x.b")
        );
        assert!(matches!(
            load_checked(&bytes[..bytes.len() - 1], &expected()),
            Err(NetError::Safetensors(_))
        ));
        assert!(matches!(
            load_checked(b"", &expected()),
            Err(NetError::Safetensors(_))
        ));
    }

    #[test]
    fn non_finite_and_non_f32_are_refused() {
        let mut t = sample();
        t[1].1 = Tensor::from_slice(&[f32::NAN], 1, &Device::Cpu).unwrap();
        let bytes = tensors_to_bytes(&t).unwrap();
        assert!(matches!(
            load_checked(&bytes, &expected()),
            Err(NetError::NonFinite { index: 0, .. })
        ));
        let f64s = Tensor::from_slice(&[1.0f64], 1, &Device::Cpu).unwrap();
        let bytes = safetensors::serialize([("x.b", &f64s)], None).unwrap();
        assert!(matches!(
            parse_f32_tensors(&bytes),
            Err(NetError::DType { .. })
        ));
        assert!(tensors_to_bytes(&[("y".into(), f64s)]).is_err());
    }
}
