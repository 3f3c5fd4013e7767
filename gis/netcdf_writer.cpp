#include "netcdf_writer.hpp"

#include <netcdf.h>
#include <ogr_spatialref.h>

#include <cerrno>
#include <cmath>
#include <cstring>

#include "atomic_file.hpp"
#include "core/error.hpp"
#include "crs.hpp"
#include "gdal_env.hpp"

namespace rainflood::gis {
namespace {

class NcFile {
public:
  NcFile(const std::filesystem::path& path, bool create) : m_path(path) {
    const int rc = create ? nc_create(path.c_str(), NC_NETCDF4 | NC_CLOBBER, &m_id) : nc_open(path.c_str(), NC_WRITE, &m_id);
    check(rc, create ? "create" : "open");
  }
  ~NcFile() {
    if (m_id >= 0) nc_close(m_id);
  }
  NcFile(const NcFile&) = delete;
  NcFile& operator=(const NcFile&) = delete;
  void close() {
    const int rc = nc_close(m_id);
    m_id = -1;
    check(rc, "close");
  }
  [[nodiscard]] int id() const { return m_id; }
  void check(int rc, const std::string& what) const {
    if (rc == NC_NOERR) return;
    const int os = errno;  // HDF5 reports a full disk as "HDF error"; the system's reason says which
    const bool space = os == ENOSPC || os == EFBIG || os == EDQUOT;
    throw IoError("gis::netcdf: '" + m_path.string() + "': " + what + " failed: " + nc_strerror(rc) +
                  (space ? std::string(" (") + std::strerror(os) + ")" : std::string()));
  }
  void text(int var, const std::string& name, const std::string& value) const {
    check(nc_put_att_text(m_id, var, name.c_str(), value.size(), value.c_str()), "attribute " + name);
  }
  void number(int var, const std::string& name, double value) const {
    check(nc_put_att_double(m_id, var, name.c_str(), NC_DOUBLE, 1, &value), "attribute " + name);
  }
  int var_id(const std::string& name) const {
    int id = -1;
    check(nc_inq_varid(m_id, name.c_str(), &id), "variable " + name);
    return id;
  }

private:
  std::filesystem::path m_path;
  int m_id = -1;
};

/// CF grid-mapping attributes for the projections PROJ names plainly; crs_wkt and spatial_ref always.
void write_grid_mapping(const NcFile& nc, int var, const std::string& wkt) {
  OGRSpatialReference srs;
  srs.importFromWkt(wkt.c_str());
  nc.text(var, "crs_wkt", wkt);
  nc.text(var, "spatial_ref", crs_wkt1(wkt));
  nc.number(var, "semi_major_axis", srs.GetSemiMajor());
  nc.number(var, "inverse_flattening", srs.GetInvFlattening());
  nc.number(var, "longitude_of_prime_meridian", srs.GetPrimeMeridian());
  if (srs.IsGeographic()) {
    nc.text(var, "grid_mapping_name", "latitude_longitude");
    return;
  }
  const char* projection = srs.GetAttrValue("PROJECTION");
  const std::string p = projection ? projection : "";
  auto parm = [&](const char* name, double fallback) { return srs.GetNormProjParm(name, fallback); };
  if (p == SRS_PT_TRANSVERSE_MERCATOR) {
    nc.text(var, "grid_mapping_name", "transverse_mercator");
    nc.number(var, "scale_factor_at_central_meridian", parm(SRS_PP_SCALE_FACTOR, 1.0));
    nc.number(var, "longitude_of_central_meridian", parm(SRS_PP_CENTRAL_MERIDIAN, 0.0));
    nc.number(var, "latitude_of_projection_origin", parm(SRS_PP_LATITUDE_OF_ORIGIN, 0.0));
  } else if (p == SRS_PT_LAMBERT_CONFORMAL_CONIC_2SP) {
    nc.text(var, "grid_mapping_name", "lambert_conformal_conic");
    const double parallels[2] = {parm(SRS_PP_STANDARD_PARALLEL_1, 0.0), parm(SRS_PP_STANDARD_PARALLEL_2, 0.0)};
    nc.check(nc_put_att_double(nc.id(), var, "standard_parallel", NC_DOUBLE, 2, parallels), "standard_parallel");
    nc.number(var, "longitude_of_central_meridian", parm(SRS_PP_CENTRAL_MERIDIAN, 0.0));
    nc.number(var, "latitude_of_projection_origin", parm(SRS_PP_LATITUDE_OF_ORIGIN, 0.0));
  } else if (p == SRS_PT_ALBERS_CONIC_EQUAL_AREA) {
    nc.text(var, "grid_mapping_name", "albers_conical_equal_area");
    const double parallels[2] = {parm(SRS_PP_STANDARD_PARALLEL_1, 0.0), parm(SRS_PP_STANDARD_PARALLEL_2, 0.0)};
    nc.check(nc_put_att_double(nc.id(), var, "standard_parallel", NC_DOUBLE, 2, parallels), "standard_parallel");
    nc.number(var, "longitude_of_central_meridian", parm(SRS_PP_LONGITUDE_OF_CENTER, 0.0));
    nc.number(var, "latitude_of_projection_origin", parm(SRS_PP_LATITUDE_OF_CENTER, 0.0));
  } else {
    return;  // crs_wkt alone carries the CRS; readers that need CF parameters get none
  }
  nc.number(var, "false_easting", parm(SRS_PP_FALSE_EASTING, 0.0));
  nc.number(var, "false_northing", parm(SRS_PP_FALSE_NORTHING, 0.0));
}

std::string udunits_for(const CrsInfo& crs) {
  if (crs.geographic) return "degrees";
  if (crs.linear_unit_m == 1.0) return "m";
  if (std::abs(crs.linear_unit_m - 0.3048) < 1e-9) return "ft";
  if (std::abs(crs.linear_unit_m - 1200.0 / 3937.0) < 1e-9) return "US_survey_foot";
  return std::to_string(crs.linear_unit_m) + " m";
}

std::vector<float> with_fill(const core::Grid<float>& values, float fill) {
  std::vector<float> out(values.data);
  for (float& v : out)
    if (!std::isfinite(v)) v = fill;
  return out;
}

}  // namespace

NetcdfSeriesWriter::NetcdfSeriesWriter(std::filesystem::path path, const core::GeoGrid& grid,
                                       std::vector<NetcdfVariable> variables, NetcdfOptions options)
    : m_path(std::move(path)), m_grid(grid), m_variables(std::move(variables)), m_options(std::move(options)) {
  ensure_gdal();
  const CrsInfo crs = describe_crs(grid.crs_wkt);
  AtomicFile out(m_path);
  {
    NcFile nc(out.temp_path(), true);
    const int id = nc.id();
    int dim_time = 0;
    int dim_y = 0;
    int dim_x = 0;
    nc.check(nc_def_dim(id, "time", NC_UNLIMITED, &dim_time), "dimension time");
    nc.check(nc_def_dim(id, "y", static_cast<size_t>(grid.ny), &dim_y), "dimension y");
    nc.check(nc_def_dim(id, "x", static_cast<size_t>(grid.nx), &dim_x), "dimension x");

    int var_time = 0;
    int var_y = 0;
    int var_x = 0;
    int var_crs = 0;
    nc.check(nc_def_var(id, "time", NC_DOUBLE, 1, &dim_time, &var_time), "variable time");
    nc.text(var_time, "standard_name", "time");
    nc.text(var_time, "long_name", "time since the start of the run");
    nc.text(var_time, "units", "seconds since " + m_options.run_start_iso8601);
    nc.text(var_time, "calendar", "standard");
    nc.text(var_time, "axis", "T");
    nc.check(nc_def_var(id, "y", NC_DOUBLE, 1, &dim_y, &var_y), "variable y");
    nc.check(nc_def_var(id, "x", NC_DOUBLE, 1, &dim_x, &var_x), "variable x");
    if (crs.geographic) {
      nc.text(var_y, "standard_name", "latitude");
      nc.text(var_y, "long_name", "latitude of the cell centre");
      nc.text(var_y, "units", "degrees_north");
      nc.text(var_x, "standard_name", "longitude");
      nc.text(var_x, "long_name", "longitude of the cell centre");
      nc.text(var_x, "units", "degrees_east");
    } else {
      const std::string units = udunits_for(crs);
      nc.text(var_y, "standard_name", "projection_y_coordinate");
      nc.text(var_y, "long_name", "y coordinate of the cell centre");
      nc.text(var_y, "units", units);
      nc.text(var_x, "standard_name", "projection_x_coordinate");
      nc.text(var_x, "long_name", "x coordinate of the cell centre");
      nc.text(var_x, "units", units);
    }
    nc.text(var_y, "axis", "Y");
    nc.text(var_x, "axis", "X");
    nc.check(nc_def_var(id, "crs", NC_INT, 0, nullptr, &var_crs), "variable crs");
    write_grid_mapping(nc, var_crs, grid.crs_wkt);
    double gt[6];
    for (int i = 0; i < 6; ++i) gt[i] = grid.gt[static_cast<std::size_t>(i)];
    std::string gt_text;
    for (int i = 0; i < 6; ++i) gt_text += (i ? " " : "") + std::to_string(gt[i]);
    nc.check(nc_put_att_double(id, var_crs, "rainflood_geotransform", NC_DOUBLE, 6, gt), "geotransform");

    for (const auto& v : m_variables) {
      int var = 0;
      const int dims3[3] = {dim_time, dim_y, dim_x};
      const int dims2[2] = {dim_y, dim_x};
      const int ndims = v.time_varying ? 3 : 2;
      nc.check(nc_def_var(id, v.name.c_str(), NC_FLOAT, ndims, v.time_varying ? dims3 : dims2, &var), "variable " + v.name);
      const size_t chunk3[3] = {1, static_cast<size_t>(grid.ny), static_cast<size_t>(grid.nx)};
      const size_t* chunk = v.time_varying ? chunk3 : chunk3 + 1;
      nc.check(nc_def_var_chunking(id, var, NC_CHUNKED, chunk), "chunking " + v.name);
      nc.check(nc_def_var_deflate(id, var, 1, 1, 4), "deflate " + v.name);
      nc.check(nc_def_var_fill(id, var, 0, &m_options.fill_value), "fill " + v.name);
      nc.text(var, "long_name", v.long_name);
      nc.text(var, "units", v.units);
      if (!v.standard_name.empty()) nc.text(var, "standard_name", v.standard_name);
      nc.text(var, "grid_mapping", "crs");
      nc.text(var, "coordinates", crs.geographic ? "y x" : "y x");
    }
    nc.text(NC_GLOBAL, "Conventions", "CF-1.8");
    nc.text(NC_GLOBAL, "title", m_options.title);
    nc.text(NC_GLOBAL, "source", "rainflood: particle rain and SPH surface flow over a DEM");
    nc.text(NC_GLOBAL, "history", m_options.history);
    nc.check(nc_enddef(id), "end of definitions");

    std::vector<double> ys(static_cast<size_t>(grid.ny));
    std::vector<double> xs(static_cast<size_t>(grid.nx));
    for (int iy = 0; iy < grid.ny; ++iy) ys[static_cast<size_t>(iy)] = grid.y_centre(iy);
    for (int ix = 0; ix < grid.nx; ++ix) xs[static_cast<size_t>(ix)] = grid.x_centre(ix);
    nc.check(nc_put_var_double(id, var_y, ys.data()), "write y");
    nc.check(nc_put_var_double(id, var_x, xs.data()), "write x");
    nc.close();
  }
  out.commit();
}

void NetcdfSeriesWriter::in_place(const std::function<void()>& write) {
  try {
    write();
  } catch (const IoError& e) {
    // NetCDF-4 (HDF5) writes in place: after a failed write the file may not open any more. It leaves
    // its final name, so that no half-written flood.nc is taken for a whole one.
    const std::filesystem::path aside = m_path.string() + ".damaged";
    std::error_code ec;
    std::filesystem::rename(m_path, aside, ec);
    throw IoError(std::string(e.what()) + (ec ? std::string() : "; the file is kept as '" + aside.string() + "'"));
  }
}

void NetcdfSeriesWriter::write_static(const std::string& name, const core::Grid<float>& values) {
  in_place([&] { write_static_in_place(name, values); });
}

void NetcdfSeriesWriter::write_static_in_place(const std::string& name, const core::Grid<float>& values) {
  NcFile nc(m_path, false);
  const auto buffer = with_fill(values, m_options.fill_value);
  nc.check(nc_put_var_float(nc.id(), nc.var_id(name), buffer.data()), "write " + name);
  nc.close();
}

NetcdfSeriesWriter::NetcdfSeriesWriter(std::filesystem::path path, const core::GeoGrid& grid,
                                       std::vector<NetcdfVariable> variables, NetcdfOptions options, std::size_t slices,
                                       double last_time_s)
    : m_path(std::move(path)), m_grid(grid), m_variables(std::move(variables)), m_options(std::move(options)),
      m_slices(slices), m_last_time(last_time_s) {
  NcFile nc(m_path, false);
  int time_dim = 0;
  nc.check(nc_inq_dimid(nc.id(), "time", &time_dim), "find the time dimension");
  size_t have = 0;
  nc.check(nc_inq_dimlen(nc.id(), time_dim, &have), "read the time dimension");
  nc.close();
  if (have < slices)
    throw IoError("gis::netcdf: '" + m_path.string() + "' holds " + std::to_string(have) + " time slices; the checkpoint expects " +
                  std::to_string(slices));
  // Slices after the checkpoint (none when the run stopped cleanly) are overwritten by the resumed run.
}

void NetcdfSeriesWriter::append(double time_s, const std::vector<const core::Grid<float>*>& slices) {
  if (m_slices > 0 && !(time_s > m_last_time))
    throw IoError("gis::netcdf: '" + m_path.string() + "': time " + std::to_string(time_s) +
                  " s does not follow the last slice at " + std::to_string(m_last_time) + " s");
  in_place([&] { append_in_place(time_s, slices); });
}

void NetcdfSeriesWriter::append_in_place(double time_s, const std::vector<const core::Grid<float>*>& slices) {
  NcFile nc(m_path, false);
  const size_t t = m_slices;
  size_t k = 0;
  for (const auto& v : m_variables) {
    if (!v.time_varying) continue;
    if (k >= slices.size() || !slices[k]) throw IoError("gis::netcdf: append needs a slice for '" + v.name + "'");
    const auto buffer = with_fill(*slices[k++], m_options.fill_value);
    const size_t start[3] = {t, 0, 0};
    const size_t count[3] = {1, static_cast<size_t>(m_grid.ny), static_cast<size_t>(m_grid.nx)};
    nc.check(nc_put_vara_float(nc.id(), nc.var_id(v.name), start, count, buffer.data()), "write " + v.name);
  }
  const size_t start1[1] = {t};
  const size_t count1[1] = {1};
  nc.check(nc_put_vara_double(nc.id(), nc.var_id("time"), start1, count1, &time_s), "write time");
  nc.close();
  ++m_slices;
  m_last_time = time_s;
}

}  // namespace rainflood::gis
