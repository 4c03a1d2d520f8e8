#pragma once
// Internal: disjoint sets over 0..n-1 (seams from contact runs, chart components).
#include <algorithm>
#include <numeric>
#include <vector>

namespace nurbs_atlas::detail {

struct UnionFind {
    std::vector<int> parent;
    explicit UnionFind(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
    int find(int x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
    }
    void unite(int a, int b) {
        a = find(a);
        b = find(b);
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
};

}  // namespace nurbs_atlas::detail
