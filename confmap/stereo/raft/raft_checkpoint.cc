// Reading the official RAFT-Stereo checkpoints without Python. libtorch 1.13's torch::pickle_load
// turns the pickled collections.OrderedDict into None (pytorch/pytorch#100741), so the zip container
// is read with libtorch's own PyTorchStreamReader and data.pkl with a small strict unpickler that
// knows exactly what torch.save writes for a state dict: protocol 2, OrderedDict, tensors rebuilt by
// torch._utils._rebuild_tensor_v2 from persistent-id storages, and the `_metadata` attribute.
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <unordered_map>

#include <ATen/ATen.h>
#include <caffe2/serialize/inline_container.h>

#include "confmap/core/error.h"
#include "confmap/stereo/raft/raft_network.h"

namespace confmap::raft {
namespace {

struct Value;
using ValuePtr = std::shared_ptr<Value>;

struct Value {
  enum Kind { kNone, kBool, kInt, kFloat, kString, kTuple, kList, kDict, kGlobal, kTensor, kStorage };
  Kind kind = kNone;
  int64_t i = 0;
  double f = 0;
  std::string s;  // a string, or a global's "module.name"
  std::vector<ValuePtr> items;
  std::vector<std::pair<ValuePtr, ValuePtr>> dict;
  at::Tensor tensor;  // a tensor, or a storage as a flat tensor of its dtype
};

ValuePtr Make(Value::Kind kind) {
  auto v = std::make_shared<Value>();
  v->kind = kind;
  return v;
}

class Unpickler {
 public:
  Unpickler(std::string path, const uint8_t* data, std::size_t size, caffe2::serialize::PyTorchStreamReader& zip)
      : path_(std::move(path)), data_(data), size_(size), zip_(zip) {}

  ValuePtr Run() {
    for (;;) {
      const uint8_t op = Byte();
      switch (op) {
        case 0x80: Byte(); break;             // PROTO
        case 0x95: Bytes(8); break;           // FRAME (protocol 4)
        case '.': return Pop();               // STOP
        case '(': marks_.push_back(stack_.size()); break;
        case ')': Push(Make(Value::kTuple)); break;
        case ']': Push(Make(Value::kList)); break;
        case '}': Push(Make(Value::kDict)); break;
        case 't': { auto t = Make(Value::kTuple); t->items = PopToMark(); Push(t); break; }
        case 0x85: case 0x86: case 0x87: {    // TUPLE1..3
          const std::size_t n = op - 0x84u;
          auto t = Make(Value::kTuple);
          if (stack_.size() < n) Bad("tuple of an empty stack");
          t->items.assign(stack_.end() - n, stack_.end());
          stack_.resize(stack_.size() - n);
          Push(t);
          break;
        }
        case 'N': Push(Make(Value::kNone)); break;
        case 0x88: case 0x89: { auto b = Make(Value::kBool); b->i = op == 0x88; Push(b); break; }
        case 'J': { auto v = Make(Value::kInt); v->i = static_cast<int32_t>(Le(4)); Push(v); break; }
        case 'K': { auto v = Make(Value::kInt); v->i = Le(1); Push(v); break; }
        case 'M': { auto v = Make(Value::kInt); v->i = Le(2); Push(v); break; }
        case 0x8a: {                           // LONG1: little-endian two's complement
          const std::size_t n = Byte();
          if (n > 8) Bad("integer wider than 64 bits");
          uint64_t u = Le(n);
          if (n > 0 && n < 8 && (u >> (8 * n - 1)) & 1) u |= ~uint64_t{0} << (8 * n);
          auto v = Make(Value::kInt);
          v->i = static_cast<int64_t>(u);
          Push(v);
          break;
        }
        case 'G': {                            // BINFLOAT, big-endian
          uint64_t u = 0;
          for (int k = 0; k < 8; ++k) u = (u << 8) | Byte();
          auto v = Make(Value::kFloat);
          std::memcpy(&v->f, &u, 8);
          Push(v);
          break;
        }
        case 'X': PushString(Le(4)); break;    // BINUNICODE
        case 0x8c: case 'U': PushString(Byte()); break;  // SHORT_BINUNICODE, SHORT_BINSTRING
        case 'c': {                            // GLOBAL module\nname\n
          auto g = Make(Value::kGlobal);
          const std::string module = Line();
          g->s = module + "." + Line();
          Push(g);
          break;
        }
        case 0x93: {                           // STACK_GLOBAL
          ValuePtr name = Pop(), module = Pop();
          if (name->kind != Value::kString || module->kind != Value::kString) Bad("STACK_GLOBAL of non-strings");
          auto g = Make(Value::kGlobal);
          g->s = module->s + "." + name->s;
          Push(g);
          break;
        }
        case 'q': memo_[Byte()] = Top(); break;
        case 'r': memo_[Le(4)] = Top(); break;
        case 0x94: memo_[memo_.size()] = Top(); break;  // MEMOIZE
        case 'h': Push(Memo(Byte())); break;
        case 'j': Push(Memo(Le(4))); break;
        case 'a': { ValuePtr v = Pop(); List(Top())->items.push_back(v); break; }
        case 'e': { auto items = PopToMark(); auto& l = List(Top())->items; l.insert(l.end(), items.begin(), items.end()); break; }
        case 's': { ValuePtr v = Pop(), k = Pop(); Dict(Top())->dict.emplace_back(k, v); break; }
        case 'u': {
          auto items = PopToMark();
          if (items.size() % 2) Bad("SETITEMS with an odd number of items");
          ValuePtr d = Dict(Top());
          for (std::size_t k = 0; k < items.size(); k += 2) d->dict.emplace_back(items[k], items[k + 1]);
          break;
        }
        case 'Q': Push(PersistentLoad(Pop())); break;
        case 'R': { ValuePtr args = Pop(), fn = Pop(); Push(Reduce(fn, args)); break; }
        case 'b': {                            // BUILD: only the state dict's _metadata, which is ignored
          ValuePtr state = Pop();
          if (Top()->kind != Value::kDict || (state->kind != Value::kDict && state->kind != Value::kNone))
            Bad("BUILD of something other than the state dict's metadata");
          break;
        }
        default:
          Fail("{}: data.pkl: unsupported pickle opcode 0x{:02x} at byte {} (not a plain state dict)", path_, op,
               pos_ - 1);
      }
    }
  }

 private:
  [[noreturn]] void Bad(const std::string& what) const {
    Fail("{}: data.pkl: {} at byte {} (not a plain state dict)", path_, what, pos_);
  }
  uint8_t Byte() {
    if (pos_ >= size_) Bad("truncated pickle");
    return data_[pos_++];
  }
  const uint8_t* Bytes(std::size_t n) {
    if (n > size_ - pos_) Bad("truncated pickle");
    const uint8_t* p = data_ + pos_;
    pos_ += n;
    return p;
  }
  uint64_t Le(std::size_t n) {
    const uint8_t* p = Bytes(n);
    uint64_t u = 0;
    for (std::size_t k = n; k-- > 0;) u = (u << 8) | p[k];
    return u;
  }
  std::string Line() {
    std::string out;
    for (char c; (c = static_cast<char>(Byte())) != '\n';) out += c;
    return out;
  }
  void PushString(std::size_t n) {
    auto v = Make(Value::kString);
    const uint8_t* p = Bytes(n);
    v->s.assign(reinterpret_cast<const char*>(p), n);
    Push(v);
  }
  void Push(ValuePtr v) { stack_.push_back(std::move(v)); }
  ValuePtr Pop() {
    if (stack_.empty() || (!marks_.empty() && stack_.size() <= marks_.back())) Bad("pop of an empty stack");
    ValuePtr v = stack_.back();
    stack_.pop_back();
    return v;
  }
  ValuePtr Top() {
    if (stack_.empty()) Bad("empty stack");
    return stack_.back();
  }
  std::vector<ValuePtr> PopToMark() {
    if (marks_.empty()) Bad("no MARK");
    const std::size_t mark = marks_.back();
    marks_.pop_back();
    std::vector<ValuePtr> items(stack_.begin() + static_cast<std::ptrdiff_t>(mark), stack_.end());
    stack_.resize(mark);
    return items;
  }
  ValuePtr Memo(uint64_t key) {
    auto it = memo_.find(key);
    if (it == memo_.end()) Bad("memo key " + std::to_string(key) + " never stored");
    return it->second;
  }
  ValuePtr List(ValuePtr v) {
    if (v->kind != Value::kList) Bad("append to a non-list");
    return v;
  }
  ValuePtr Dict(ValuePtr v) {
    if (v->kind != Value::kDict) Bad("setitem on a non-dict");
    return v;
  }

  // ('storage', torch.FloatStorage, key, location, numel) → the record data/<key> as a flat tensor.
  ValuePtr PersistentLoad(const ValuePtr& pid) {
    if (pid->kind != Value::kTuple || pid->items.size() != 5 || pid->items[0]->kind != Value::kString ||
        pid->items[0]->s != "storage" || pid->items[1]->kind != Value::kGlobal ||
        pid->items[2]->kind != Value::kString || pid->items[4]->kind != Value::kInt)
      Bad("a persistent id that is not a tensor storage");
    const std::string& type = pid->items[1]->s;
    static const std::map<std::string, at::ScalarType> kTypes = {
        {"torch.FloatStorage", at::kFloat}, {"torch.DoubleStorage", at::kDouble}, {"torch.HalfStorage", at::kHalf},
        {"torch.BFloat16Storage", at::kBFloat16}, {"torch.LongStorage", at::kLong}, {"torch.IntStorage", at::kInt}};
    auto type_it = kTypes.find(type);
    if (type_it == kTypes.end()) Bad("unsupported storage type " + type);
    const std::string& key = pid->items[2]->s;
    auto cached = storages_.find(key);
    if (cached != storages_.end()) return cached->second;
    const int64_t numel = pid->items[4]->i;
    const std::string record = "data/" + key;
    if (!zip_.hasRecord(record)) Fail("{}: the checkpoint has no storage record {}", path_, record);
    auto [ptr, bytes] = zip_.getRecord(record);
    auto v = Make(Value::kStorage);
    v->tensor = at::empty({numel}, at::TensorOptions().dtype(type_it->second));
    const std::size_t need = static_cast<std::size_t>(numel) * v->tensor.element_size();
    if (bytes < need) Fail("{}: storage record {} holds {} bytes, {} expected", path_, record, bytes, need);
    std::memcpy(v->tensor.data_ptr(), ptr.get(), need);
    storages_[key] = v;
    return v;
  }

  ValuePtr Reduce(const ValuePtr& fn, const ValuePtr& args) {
    if (fn->kind != Value::kGlobal || args->kind != Value::kTuple) Bad("REDUCE of a non-global");
    if (fn->s == "collections.OrderedDict") {
      if (!args->items.empty()) Bad("OrderedDict built from arguments");
      return Make(Value::kDict);
    }
    if (fn->s == "torch._utils._rebuild_tensor_v2") {
      // (storage, storage_offset, size, stride, requires_grad, backward_hooks[, metadata])
      const auto& a = args->items;
      if (a.size() < 6 || a[0]->kind != Value::kStorage || a[1]->kind != Value::kInt || a[2]->kind != Value::kTuple ||
          a[3]->kind != Value::kTuple || a[2]->items.size() != a[3]->items.size())
        Bad("malformed _rebuild_tensor_v2 arguments");
      std::vector<int64_t> sizes, strides;
      int64_t last = a[1]->i;
      for (std::size_t k = 0; k < a[2]->items.size(); ++k) {
        if (a[2]->items[k]->kind != Value::kInt || a[3]->items[k]->kind != Value::kInt) Bad("non-integer tensor shape");
        sizes.push_back(a[2]->items[k]->i);
        strides.push_back(a[3]->items[k]->i);
        if (sizes.back() < 0 || strides.back() < 0) Bad("negative tensor shape");
        if (sizes.back() == 0) last = -1;
        if (last >= 0) last += (sizes.back() - 1) * strides.back();
      }
      if (a[1]->i < 0 || last >= a[0]->tensor.numel()) Bad("a tensor that reaches past its storage");
      auto t = Make(Value::kTensor);
      t->tensor = a[0]->tensor.as_strided(sizes, strides, a[1]->i);
      return t;
    }
    Bad("unsupported global " + fn->s);
  }

  std::string path_;
  const uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
  caffe2::serialize::PyTorchStreamReader& zip_;
  std::vector<ValuePtr> stack_;
  std::vector<std::size_t> marks_;
  std::unordered_map<uint64_t, ValuePtr> memo_;
  std::unordered_map<std::string, ValuePtr> storages_;
};

}  // namespace

StateDict LoadCheckpoint(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) Fail("{}: cannot read the checkpoint (no such file)", path);
  std::unique_ptr<caffe2::serialize::PyTorchStreamReader> zip;
  try {
    zip = std::make_unique<caffe2::serialize::PyTorchStreamReader>(path);
  } catch (const std::exception& e) {
    std::string what = e.what();
    what = what.substr(0, what.find('\n'));
    Fail("{}: not a PyTorch zip checkpoint (torch.save of PyTorch >= 1.6): {}", path, what);
  }
  if (!zip->hasRecord("data.pkl")) Fail("{}: the checkpoint has no data.pkl", path);
  auto [pickle, pickle_size] = zip->getRecord("data.pkl");
  Unpickler unpickler(path, static_cast<const uint8_t*>(pickle.get()), pickle_size, *zip);
  ValuePtr root = unpickler.Run();
  if (root->kind != Value::kDict) Fail("{}: data.pkl does not hold a state dict (a dict of tensors)", path);
  StateDict out;
  for (const auto& [k, v] : root->dict) {
    if (k->kind != Value::kString) Fail("{}: a state-dict key that is not a string", path);
    if (v->kind != Value::kTensor)
      Fail("{}: state-dict entry {} is not a tensor (a training checkpoint? save the model's state_dict)", path, k->s);
    std::string name = k->s;
    if (name.rfind("module.", 0) == 0) name = name.substr(7);
    out.emplace_back(name, v->tensor);
  }
  return out;
}

}  // namespace confmap::raft
