// The committed sample_dems/ files are what src/terrain/sample_dems.cpp generates.
#include <gtest/gtest.h>

#include "gis/crs.hpp"
#include "gis/gis_test_util.hpp"
#include "terrain/sample_dems.hpp"

using namespace rainflood;

TEST(SampleDems, CommittedFilesMatchTheGenerator) {
  for (const auto& sample : terrain::make_sample_dems()) {
    SCOPED_TRACE(sample.file_name);
    const auto ds = test_support::gdal_open(std::filesystem::path(RAINFLOOD_SAMPLE_DEMS_DIR) / sample.file_name);
    ASSERT_TRUE(ds) << "regenerate with: rainflood make-sample-dems sample_dems";
    const auto& z = sample.terrain.elevation;
    ASSERT_EQ(ds->GetRasterXSize(), z.nx);
    ASSERT_EQ(ds->GetRasterYSize(), z.ny);
    double gt[6];
    ds->GetGeoTransform(gt);
    for (int i = 0; i < 6; ++i) EXPECT_EQ(gt[i], sample.terrain.grid.gt[static_cast<std::size_t>(i)]);
    OGRSpatialReference expected;
    expected.importFromEPSG(sample.epsg);
    EXPECT_TRUE(test_support::same_srs(ds->GetSpatialRef(), &expected));
    std::vector<float> values(z.size());
    ASSERT_EQ(ds->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, z.nx, z.ny, values.data(), z.nx, z.ny, GDT_Float32, 0, 0),
              CE_None);
    double worst = 0;
    for (std::size_t i = 0; i < values.size(); ++i)
      worst = std::max(worst, std::abs(static_cast<double>(values[i]) - z.data[i]));
    EXPECT_LT(worst, 1e-4) << "largest difference [m]";
  }
}
