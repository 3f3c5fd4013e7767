#pragma once
// A check of a classic NetCDF file's header (CDF-1, CDF-2, CDF-5) before the netCDF library reads it.
// The library sizes its allocations from the header's counts: a damaged count asks it for gigabytes
// (found by fuzzing, tests/fuzz). Files of other formats (NetCDF-4 is HDF5) pass untouched.
#include <string>

namespace rainflood::gis {

/// Throws InputError naming `what` and the file when `path` is a classic NetCDF file whose header
/// does not fit in the file: a list, a name or an attribute longer than the bytes left, a variable of
/// an unknown type or dimension, or of more values (its dimensions' lengths, the record count for the
/// record dimension) than the file's bytes hold. Reads at most the header's bytes; does nothing for other files.
void refuse_damaged_netcdf(const std::string& path, const std::string& what);

/// The file of a GDAL subdataset name NETCDF:"file":variable (or NETCDF:file:variable).
std::string netcdf_file_of(const std::string& subdataset);

}  // namespace rainflood::gis
