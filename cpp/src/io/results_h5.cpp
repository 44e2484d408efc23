#include "beltcore/io/results_h5.hpp"

#include <hdf5.h>

#include <algorithm>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <variant>
#include <vector>

#include "beltcore/common/build_info.hpp"
#include "beltcore/pipeline/result_datasets.hpp"

namespace beltcore {

namespace {

void check(herr_t status, const char* what) {
  if (status < 0) throw std::runtime_error(std::string("HDF5: ") + what + " failed");
}
hid_t check_id(hid_t id, const char* what) {
  if (id < 0) throw std::runtime_error(std::string("HDF5: ") + what + " failed");
  return id;
}

// Datasets are stored in chunks of whole rows (time samples) of at most kChunkBytes (one
// row if longer): a sample range reads without the whole dataset, and a chunk stays below
// HDF5's 4 GB limit however long the run. Those the table marks (ResultDataset::deflate)
// are byte shuffled and deflated at level 1; the shuffle groups the bytes of equal
// significance before deflate. The Python writer uses the same filters, with h5py's chunk
// shapes.
constexpr hsize_t kChunkBytes = hsize_t{1} << 20;

// The HDF5 type of a dataset's elements.
hid_t native_type(double) { return H5T_NATIVE_DOUBLE; }
hid_t native_type(std::int8_t) { return H5T_NATIVE_INT8; }
hid_t native_type(std::int32_t) { return H5T_NATIVE_INT32; }

std::vector<hsize_t> hdf5_shape(const char* axes, const ResultSizes& sizes) {
  const std::vector<std::size_t> shape = dataset_shape(axes, sizes);
  return {shape.begin(), shape.end()};
}

template <typename T>
void dataset(hid_t file, const char* name, const std::vector<T>& data, std::vector<hsize_t> shape,
             bool deflate = false) {
  const hid_t type = native_type(T{});
  hsize_t count = 1;
  for (hsize_t d : shape) count *= d;
  if (count != data.size()) throw std::runtime_error(std::string("HDF5: bad shape of ") + name);
  const hid_t space = check_id(
      H5Screate_simple(static_cast<int>(shape.size()), shape.data(), nullptr), "H5Screate_simple");
  const hid_t plist = check_id(H5Pcreate(H5P_DATASET_CREATE), "H5Pcreate");
  bool empty = count == 0;
  if (!empty) {
    std::vector<hsize_t> chunk = shape;
    const hsize_t row_bytes = count / shape[0] * sizeof(T);
    chunk[0] = std::clamp<hsize_t>(kChunkBytes / row_bytes, 1, shape[0]);
    check(H5Pset_chunk(plist, static_cast<int>(chunk.size()), chunk.data()), "H5Pset_chunk");
    if (deflate) {
      check(H5Pset_shuffle(plist), "H5Pset_shuffle");
      check(H5Pset_deflate(plist, 1), "H5Pset_deflate");
    }
  }
  const hid_t set =
      check_id(H5Dcreate2(file, name, type, space, H5P_DEFAULT, plist, H5P_DEFAULT), name);
  if (!empty) check(H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), name);
  H5Dclose(set);
  H5Pclose(plist);
  H5Sclose(space);
}

void string_attribute(hid_t file, const char* name, const std::string& value) {
  const hid_t type = check_id(H5Tcopy(H5T_C_S1), "H5Tcopy");
  check(H5Tset_size(type, H5T_VARIABLE), "H5Tset_size");
  check(H5Tset_cset(type, H5T_CSET_UTF8), "H5Tset_cset");
  const hid_t space = check_id(H5Screate(H5S_SCALAR), "H5Screate");
  const hid_t attr = check_id(H5Acreate2(file, name, type, space, H5P_DEFAULT, H5P_DEFAULT), name);
  const char* text = value.c_str();
  check(H5Awrite(attr, type, &text), name);
  H5Aclose(attr);
  H5Sclose(space);
  H5Tclose(type);
}

void double_attribute(hid_t file, const char* name, double value) {
  const hid_t space = check_id(H5Screate(H5S_SCALAR), "H5Screate");
  const hid_t attr =
      check_id(H5Acreate2(file, name, H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT), name);
  check(H5Awrite(attr, H5T_NATIVE_DOUBLE, &value), name);
  H5Aclose(attr);
  H5Sclose(space);
}

// Names joined by commas, as the attributes list them.
template <std::size_t N>
std::string comma_separated(const std::array<const char*, N>& names) {
  std::string text;
  for (const char* name : names) text += (text.empty() ? "" : ",") + std::string(name);
  return text;
}

// A span's member as written: a point's or vector's two components, a real array, or
// complex values with a trailing axis of two (real, imaginary), as the Python writer does.
std::vector<double> span_values(const Eigen::Vector2d& v) { return {v.x(), v.y()}; }
const std::vector<double>& span_values(const std::vector<double>& values) { return values; }
std::vector<double> span_values(const std::vector<std::complex<double>>& values) {
  std::vector<double> out;
  out.reserve(2 * values.size());
  for (const auto& v : values) out.insert(out.end(), {v.real(), v.imag()});
  return out;
}

void write_spans(hid_t file, const std::vector<SpanProbes>& spans, ResultSizes sizes,
                 const std::vector<double>& frequencies,
                 const std::vector<std::string>& pulley_names) {
  dataset(file, kFrequencyDataset.name, frequencies, hdf5_shape(kFrequencyDataset.axes, sizes));
  const hid_t group =
      check_id(H5Gcreate2(file, "spans", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "spans");
  for (std::size_t i = 0; i < spans.size(); ++i) {
    const SpanProbes& s = spans[i];
    const std::string name = std::to_string(i);
    const hid_t g = check_id(H5Gcreate2(group, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                             "span group");
    sizes.probes = static_cast<std::size_t>(s.probes());
    string_attribute(g, "from", pulley_names.at(s.from));
    string_attribute(g, "to", pulley_names.at(s.to));
    double_attribute(g, "length_m", s.length_m);
    for (const SpanDataset& d : kSpanDatasets) {
      std::visit(
          [&](auto member) {
            dataset(g, d.name, span_values(s.*member), hdf5_shape(d.axes, sizes));
          },
          d.member);
    }
    H5Gclose(g);
  }
  H5Gclose(group);
}

}  // namespace

void write_results_h5(const std::string& path, const SimulationResult& r,
                      const std::vector<SpanProbes>& spans,
                      const std::vector<double>& analysis_frequencies_hz,
                      const std::vector<std::string>& pulley_names, const std::string& spec_json,
                      const std::string& config_toml, double static_tension_n) {
  const std::string tmp = path + ".tmp";
  nlohmann::json solver = nlohmann::json::object();
  visit_solver_statistics(r,
                          [&](const char* name, auto value, const char*) { solver[name] = value; });
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors become exceptions, not prints
  const hid_t file = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file < 0) throw std::runtime_error("cannot create " + tmp);
  try {
    const ResultSizes sizes = result_sizes(r, analysis_frequencies_hz.size());
    for (const ResultDataset& d : kResultDatasets) {
      std::visit(
          [&](auto member) {
            dataset(file, d.name, r.*member, hdf5_shape(d.axes, sizes), d.deflate);
          },
          d.member);
    }
    string_attribute(file, "config_toml", config_toml);
    string_attribute(file, "model_spec_json", spec_json);
    string_attribute(file, "solver_json", solver.dump());
    double_attribute(file, "settle_s", r.settle_s);
    double_attribute(file, "static_tension_n", static_tension_n);
    string_attribute(file, "beltcore_version", build_info().beltcore_version);
    string_attribute(file, "contact_kinds", comma_separated(kContactKindNames));
    string_attribute(file, "onset_points", comma_separated(kContactPointNames));
    write_spans(file, spans, sizes, analysis_frequencies_hz, pulley_names);
  } catch (...) {
    H5Fclose(file);
    std::remove(tmp.c_str());
    throw;
  }
  if (H5Fclose(file) < 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error("HDF5: closing " + tmp + " failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {  // e.g. a folder made at `path` during the run
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot rename " + tmp + " to " + path + ": " + ec.message());
  }
}

}  // namespace beltcore
