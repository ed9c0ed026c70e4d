// Records: u16 name length, name, u8 kind (1 float32 tensor, 2 int64); a tensor then has u8
// rank, rank × i64 sizes and its values; an integer its 8 bytes. Little-endian, as the host.
#include "tensor_archive.hpp"

#include <cstring>
#include <stdexcept>

namespace couav::rl {
namespace {

constexpr std::uint8_t kFloatTensor = 1;
constexpr std::uint8_t kInteger = 2;
constexpr std::size_t kMaxRank = 8;

template <class T>
void put(std::string& out, T value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof value);
}

std::string joined(std::string_view prefix, const std::string& name) {
  return std::string(prefix) + "." + name;
}

}  // namespace

void TensorWriter::header(std::string_view name, std::uint8_t kind) {
  put(out_, static_cast<std::uint16_t>(name.size()));
  out_.append(name);
  put(out_, kind);
}

void TensorWriter::tensor(std::string_view name, const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kFloat32).contiguous();
  header(name, kFloatTensor);
  put(out_, static_cast<std::uint8_t>(c.dim()));
  for (const std::int64_t size : c.sizes()) put(out_, size);
  out_.append(reinterpret_cast<const char*>(c.data_ptr<float>()),
              static_cast<std::size_t>(c.numel()) * sizeof(float));
}

void TensorWriter::integer(std::string_view name, std::int64_t value) {
  header(name, kInteger);
  put(out_, value);
}

void TensorWriter::module(std::string_view prefix, const torch::nn::Module& m) {
  for (const auto& p : m.named_parameters()) tensor(joined(prefix, p.key()), p.value());
  for (const auto& b : m.named_buffers()) tensor(joined(prefix, b.key()), b.value());
}

void TensorReader::take(void* to, std::size_t n, std::string_view name) {
  if (n > in_.size() - at_) {
    throw std::runtime_error("checkpoint record " + std::string(name) + ": truncated");
  }
  std::memcpy(to, in_.data() + at_, n);
  at_ += n;
}

void TensorReader::header(std::string_view name, std::uint8_t kind) {
  std::uint16_t length = 0;
  take(&length, sizeof length, name);
  if (length != name.size() || in_.compare(std::min(at_, in_.size()), length, name) != 0) {
    throw std::runtime_error("checkpoint record " + std::string(name) +
                             ": another record is in its place");
  }
  at_ += length;
  std::uint8_t got = 0;
  take(&got, sizeof got, name);
  if (got != kind) throw std::runtime_error("checkpoint record " + std::string(name) + ": kind");
}

void TensorReader::tensor(std::string_view name, torch::Tensor& into) {
  header(name, kFloatTensor);
  const std::string what = "checkpoint record " + std::string(name);
  std::uint8_t rank = 0;
  take(&rank, sizeof rank, name);
  if (rank != into.dim() || rank > kMaxRank) throw std::runtime_error(what + ": rank");
  for (std::uint8_t d = 0; d < rank; ++d) {
    std::int64_t size = 0;
    take(&size, sizeof size, name);
    if (size != into.size(d)) throw std::runtime_error(what + ": shape");
  }
  torch::Tensor values = torch::empty(into.sizes(), torch::kFloat32);
  take(values.data_ptr<float>(), static_cast<std::size_t>(values.numel()) * sizeof(float), name);
  if (!torch::isfinite(values).all().item<bool>()) {
    throw std::runtime_error(what + ": a value is not finite");
  }
  const torch::NoGradGuard no_grad;
  into.copy_(values);
}

std::int64_t TensorReader::integer(std::string_view name) {
  header(name, kInteger);
  std::int64_t value = 0;
  take(&value, sizeof value, name);
  return value;
}

void TensorReader::module(std::string_view prefix, torch::nn::Module& m) {
  for (auto& p : m.named_parameters()) tensor(joined(prefix, p.key()), p.value());
  for (auto& b : m.named_buffers()) tensor(joined(prefix, b.key()), b.value());
}

void TensorReader::finish() const {
  if (at_ != in_.size()) {
    throw std::runtime_error("checkpoint: " + std::to_string(in_.size() - at_) +
                             " bytes after the last record");
  }
}

}  // namespace couav::rl
