// An optional value kept on the heap, one pointer wide when empty: for rarely present members
// of types that exist by the million (an inline std::optional<Mat4> made every scene Object 136
// bytes larger).
#pragma once

#include <memory>

namespace sfft {

template <class T>
class HeapOptional {
  public:
    HeapOptional() = default;
    HeapOptional(const T& value) : value_(std::make_unique<T>(value)) {}
    HeapOptional(const HeapOptional& other) : value_(Copy(other)) {}
    HeapOptional(HeapOptional&&) noexcept = default;
    HeapOptional& operator=(const HeapOptional& other) {
        if (this != &other) value_ = Copy(other);
        return *this;
    }
    HeapOptional& operator=(HeapOptional&&) noexcept = default;
    HeapOptional& operator=(const T& value) {
        value_ = std::make_unique<T>(value);
        return *this;
    }

    bool has_value() const { return value_ != nullptr; }
    explicit operator bool() const { return has_value(); }
    const T& operator*() const { return *value_; }
    T& operator*() { return *value_; }
    const T* operator->() const { return value_.get(); }
    T* operator->() { return value_.get(); }

  private:
    static std::unique_ptr<T> Copy(const HeapOptional& other) {
        return other.value_ ? std::make_unique<T>(*other.value_) : nullptr;
    }
    std::unique_ptr<T> value_;
};

}  // namespace sfft
