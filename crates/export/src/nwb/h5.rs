//! Small writers of the HDF5 objects NWB is made of: typed groups, text and number
//! attributes, text and array datasets, as pynwb stores them.

use crate::uuid::uuid4;
use hdf5::types::{VarLenAscii, VarLenUnicode};
use hdf5::{Group, H5Type, Location};

/// The `namespace`, `neurodata_type` and a fresh `object_id` of a typed NWB object.
pub(crate) fn typed(
    location: &Location,
    namespace: &str,
    neurodata_type: &str,
) -> hdf5::Result<()> {
    text_attr(location, "namespace", namespace)?;
    text_attr(location, "neurodata_type", neurodata_type)?;
    let id = uuid4().map_err(|e| hdf5::Error::from(format!("no random object_id: {e}")))?;
    text_attr(location, "object_id", &id)
}

/// UTF-8 variable-length text, as pynwb stores text.
pub(crate) fn unicode(text: &str) -> hdf5::Result<VarLenUnicode> {
    text.parse()
        .map_err(|e| hdf5::Error::from(format!("text {text:?}: {e}")))
}

/// ASCII variable-length text, as pynwb stores dates.
pub(crate) fn ascii(text: &str) -> hdf5::Result<VarLenAscii> {
    VarLenAscii::from_ascii(text).map_err(|e| hdf5::Error::from(format!("text {text:?}: {e}")))
}

/// A scalar text attribute.
pub(crate) fn text_attr(location: &Location, name: &str, value: &str) -> hdf5::Result<()> {
    location
        .new_attr::<VarLenUnicode>()
        .shape(())
        .create(name)?
        .write_scalar(&unicode(value)?)
}

/// A scalar float64 attribute.
pub(crate) fn number_attr(location: &Location, name: &str, value: f64) -> hdf5::Result<()> {
    location
        .new_attr::<f64>()
        .shape(())
        .create(name)?
        .write_scalar(&value)
}

/// A scalar text dataset.
pub(crate) fn text_dataset(group: &Group, name: &str, value: &str) -> hdf5::Result<hdf5::Dataset> {
    let dataset = group
        .new_dataset::<VarLenUnicode>()
        .shape(())
        .create(name)?;
    dataset.write_scalar(&unicode(value)?)?;
    Ok(dataset)
}

/// A dataset of `shape` holding `data` (row-major).
pub(crate) fn array<T: H5Type>(
    group: &Group,
    name: &str,
    shape: &[usize],
    data: &[T],
) -> hdf5::Result<hdf5::Dataset> {
    let dataset = group.new_dataset::<T>().shape(shape).create(name)?;
    if !data.is_empty() {
        dataset.write_raw(data)?;
    }
    Ok(dataset)
}
