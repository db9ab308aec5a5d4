// A persistent (immutable, structurally shared) vector: a trie with 32-element
// leaves under 8-way inner nodes. `set` copies only the path to one leaf
// (O(log n) small nodes) and shares the rest, so keeping every intermediate state
// of a run costs little. Inner nodes are narrow because copying one costs an
// atomic reference-count increment per child.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <memory>
#include <vector>

namespace hrcplan {

template <class T> class PersistentVector {
    static constexpr unsigned leaf_bits = 5;
    static constexpr std::size_t leaf_width = std::size_t{1} << leaf_bits;
    static constexpr unsigned bits = 3; // inner nodes
    static constexpr std::size_t width = std::size_t{1} << bits;
    static constexpr std::size_t mask = width - 1;

    struct Node {
        virtual ~Node() = default;
    };
    struct Inner final : Node {
        std::array<std::shared_ptr<const Node>, width> kids{};
    };
    struct Leaf final : Node {
        std::array<T, leaf_width> values{};
    };

  public:
    PersistentVector() = default;

    /// O(n).
    explicit PersistentVector(const std::vector<T>& values) : size_(values.size()) {
        while (capacity() < size_)
            ++depth_;
        root_ = build(values, 0, depth_);
    }

    [[nodiscard]] std::size_t size() const noexcept { return size_; }

    /// O(log32 n).
    [[nodiscard]] const T& operator[](std::size_t i) const {
        const Node* n = root_.get();
        std::size_t leaf = i >> leaf_bits;
        for (unsigned level = depth_; level > 0; --level)
            n = static_cast<const Inner*>(n)->kids[(leaf >> ((level - 1) * bits)) & mask].get();
        return static_cast<const Leaf*>(n)->values[i & (leaf_width - 1)];
    }

    /// A new vector with element i replaced; this one is unchanged. O(log32 n).
    [[nodiscard]] PersistentVector set(std::size_t i, T value) const {
        PersistentVector out = *this;
        out.root_ = set_in(root_.get(), depth_, i, std::move(value));
        return out;
    }

    [[nodiscard]] std::vector<T> to_vector() const {
        std::vector<T> out;
        out.reserve(size_);
        for (std::size_t i = 0; i < size_; ++i)
            out.push_back((*this)[i]);
        return out;
    }

    /// The root's identity: equal roots mean equal contents (for cheap hashing of
    /// unchanged parts).
    [[nodiscard]] const void* identity() const noexcept { return root_.get(); }

    /// Bytes of the nodes reachable from this vector that `seen` does not hold yet;
    /// adds them to `seen`. For measuring structural sharing.
    template <class Set> std::size_t unshared_bytes(Set& seen) const {
        return bytes(root_.get(), depth_, seen);
    }

    /// f(i) for every index i where this vector and `other` may differ, in
    /// increasing order: the subtrees they share are skipped, so a vector and one
    /// made from it by k set()s cost O(k log n). Vectors of different sizes are
    /// compared element by element (f for every index of either past the shorter).
    template <class F> void for_each_difference(const PersistentVector& other, F&& f) const {
        if (size_ != other.size_ || depth_ != other.depth_) {
            const std::size_t n = std::max(size_, other.size_);
            for (std::size_t i = 0; i < n; ++i)
                if (i >= size_ || i >= other.size_ || !((*this)[i] == other[i]))
                    f(i);
            return;
        }
        differences(root_.get(), other.root_.get(), depth_, 0, f);
    }

    friend bool operator==(const PersistentVector& a, const PersistentVector& b) {
        if (a.size_ != b.size_)
            return false;
        if (a.root_ == b.root_)
            return true;
        for (std::size_t i = 0; i < a.size_; ++i)
            if (!(a[i] == b[i]))
                return false;
        return true;
    }

  private:
    [[nodiscard]] std::size_t capacity() const noexcept { return leaf_width << (depth_ * bits); }

    static std::shared_ptr<const Node> build(const std::vector<T>& values, std::size_t first,
                                             unsigned level) {
        if (level == 0) {
            auto leaf = std::make_shared<Leaf>();
            for (std::size_t k = 0; k < leaf_width && first + k < values.size(); ++k)
                leaf->values[k] = values[first + k];
            return leaf;
        }
        auto inner = std::make_shared<Inner>();
        std::size_t span = leaf_width << ((level - 1) * bits);
        for (std::size_t k = 0; k < width && first + k * span < values.size(); ++k)
            inner->kids[k] = build(values, first + k * span, level - 1);
        return inner;
    }

    static std::shared_ptr<const Node> set_in(const Node* n, unsigned level, std::size_t i,
                                              T value) {
        if (level == 0) {
            auto leaf = std::make_shared<Leaf>(*static_cast<const Leaf*>(n));
            leaf->values[i & (leaf_width - 1)] = std::move(value);
            return leaf;
        }
        auto inner = std::make_shared<Inner>(*static_cast<const Inner*>(n));
        std::size_t k = ((i >> leaf_bits) >> ((level - 1) * bits)) & mask;
        inner->kids[k] = set_in(inner->kids[k].get(), level - 1, i, std::move(value));
        return inner;
    }

    template <class F>
    void differences(const Node* a, const Node* b, unsigned level, std::size_t first, F& f) const {
        if (a == b)
            return;
        if (level == 0) {
            const auto& va = static_cast<const Leaf*>(a)->values;
            const auto& vb = static_cast<const Leaf*>(b)->values;
            for (std::size_t k = 0; k < leaf_width && first + k < size_; ++k)
                if (!(va[k] == vb[k]))
                    f(first + k);
            return;
        }
        const auto& ka = static_cast<const Inner*>(a)->kids;
        const auto& kb = static_cast<const Inner*>(b)->kids;
        const std::size_t span = leaf_width << ((level - 1) * bits);
        for (std::size_t k = 0; k < width && first + k * span < size_; ++k)
            differences(ka[k].get(), kb[k].get(), level - 1, first + k * span, f);
    }

    template <class Set> static std::size_t bytes(const Node* n, unsigned level, Set& seen) {
        if (!n || !seen.insert(n).second)
            return 0;
        if (level == 0)
            return sizeof(Leaf);
        std::size_t total = sizeof(Inner);
        for (const auto& kid : static_cast<const Inner*>(n)->kids)
            total += bytes(kid.get(), level - 1, seen);
        return total;
    }

    std::shared_ptr<const Node> root_ = std::make_shared<Leaf>();
    std::size_t size_ = 0;
    unsigned depth_ = 0;
};

} // namespace hrcplan
