// The agents' checkpoint format for tensors: named float32 tensors and integers written in a
// fixed order, read back only into tensors of the shapes the reader already has. Private to
// couav::rl. It replaces libtorch's archive (torch::serialize, a TorchScript zip read by
// TorchScript's unpickler), which crashes on malformed input (a SEGV in
// ScriptTypeParser::parseClassConstant, found by the checkpoint fuzz target) and lets a file
// give a parameter any shape. Here a file can neither choose a size to allocate nor a shape:
// every record must carry the expected name and the target's shape, every value must be
// finite, and a defect throws std::runtime_error naming the record.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <string>
#include <string_view>

namespace couav::rl {

class TensorWriter {
 public:
  /// A float32 tensor (copied contiguous).
  void tensor(std::string_view name, const torch::Tensor& t);
  void integer(std::string_view name, std::int64_t value);
  /// Every parameter and buffer of `m`, in its registration order, named prefix.<name>.
  void module(std::string_view prefix, const torch::nn::Module& m);
  [[nodiscard]] const std::string& bytes() const { return out_; }

 private:
  void header(std::string_view name, std::uint8_t kind);
  std::string out_;
};

class TensorReader {
 public:
  explicit TensorReader(std::string bytes) : in_(std::move(bytes)) {}
  /// The next record: `name`, a float32 tensor of `into`'s shape, finite; copied into `into`.
  void tensor(std::string_view name, torch::Tensor& into);
  [[nodiscard]] std::int64_t integer(std::string_view name);
  /// module() of TensorWriter, into `m`'s parameters and buffers.
  void module(std::string_view prefix, torch::nn::Module& m);
  /// Throws unless every byte was read.
  void finish() const;

 private:
  void header(std::string_view name, std::uint8_t kind);
  void take(void* to, std::size_t n, std::string_view name);
  std::string in_;
  std::size_t at_ = 0;
};

}  // namespace couav::rl
