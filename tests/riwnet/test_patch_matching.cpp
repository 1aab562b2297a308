// Cross-scale patch matching (PTI) against direct evaluations of the paper's equations 1-3.
#include <riw/riwnet/patch_matching.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace riw::riwnet {
namespace {

PatchMatchingOptions options(int64_t c, int64_t e, int64_t r, int64_t stride = 1) {
  PatchMatchingOptions o;
  o.channels = c;
  o.embed_channels = e;
  o.patch = r;
  o.key_stride = stride;
  return o;
}

/// Value of x[b, :, y, x] patch element, zero outside the map (the unfold padding).
double at(const torch::Tensor& t, int64_t b, int64_t c, int64_t y, int64_t x) {
  if (y < 0 || x < 0 || y >= t.size(2) || x >= t.size(3)) return 0.0;
  return t[b][c][y][x].item<double>();
}

/// Equations 1-3 evaluated by loops: score(i, j) = sum over patch offsets of theta . phi, softmax
/// over j, and every query position spreads its softmax-weighted value patches back (mean).
torch::Tensor naiveMatchedValues(CrossScalePatchMatchingImpl& m, const torch::Tensor& fine, const torch::Tensor& coarse,
                                 int64_t r) {
  const torch::Tensor q = m.theta(fine), k = m.phi(coarse), v = m.g(coarse);
  const int64_t b_n = fine.size(0), e = q.size(1), c = v.size(1), hf = fine.size(2), wf = fine.size(3);
  const int64_t hc = coarse.size(2), wc = coarse.size(3), pad = r / 2;
  torch::Tensor out = torch::zeros({b_n, c, hf, wf}, torch::kFloat64);
  for (int64_t b = 0; b < b_n; ++b)
    for (int64_t y = 0; y < hf; ++y)
      for (int64_t x = 0; x < wf; ++x) {
        std::vector<double> scores;
        for (int64_t ky = 0; ky < hc; ++ky)
          for (int64_t kx = 0; kx < wc; ++kx) {
            double s = 0;
            for (int64_t ch = 0; ch < e; ++ch)
              for (int64_t dy = -pad; dy <= pad; ++dy)
                for (int64_t dx = -pad; dx <= pad; ++dx) s += at(q, b, ch, y + dy, x + dx) * at(k, b, ch, ky + dy, kx + dx);
            scores.push_back(s / std::sqrt(static_cast<double>(e * r * r)));
          }
        double mx = -1e300, sum = 0;
        for (double s : scores) mx = std::max(mx, s);
        for (double& s : scores) sum += (s = std::exp(s - mx));
        // The value patch of key j lands around the query: out(y+dy, x+dx) += w * v_j(dy, dx).
        for (int64_t j = 0; j < hc * wc; ++j) {
          const double w = scores[static_cast<size_t>(j)] / sum;
          const int64_t ky = j / wc, kx = j % wc;
          for (int64_t dy = -pad; dy <= pad; ++dy)
            for (int64_t dx = -pad; dx <= pad; ++dx) {
              const int64_t oy = y + dy, ox = x + dx;
              if (oy < 0 || ox < 0 || oy >= hf || ox >= wf) continue;
              for (int64_t ch = 0; ch < c; ++ch)
                out[b][ch][oy][ox] += w * at(v, b, ch, ky + dy, kx + dx) / static_cast<double>(r * r);
            }
        }
      }
  return out;
}

TEST(PatchMatching, SinglePixelPatchesAreSoftmaxAttention) {
  torch::manual_seed(1);
  CrossScalePatchMatching m(options(3, 2, 1));
  const torch::Tensor fine = torch::randn({2, 3, 4, 5}), coarse = torch::randn({2, 3, 2, 3});
  torch::NoGradGuard no_grad;
  // r = 1: softmax_j(theta_i . phi_j / sqrt(E)) g_j, the plain embedded-Gaussian non-local block.
  const torch::Tensor q = m->theta(fine).flatten(2).transpose(1, 2);  // [B, Nq, E]
  const torch::Tensor k = m->phi(coarse).flatten(2);                  // [B, E, Nk]
  const torch::Tensor v = m->g(coarse).flatten(2).transpose(1, 2);    // [B, Nk, C]
  const torch::Tensor expected = torch::softmax(torch::bmm(q, k) / std::sqrt(2.0), 2).bmm(v).transpose(1, 2).reshape({2, 3, 4, 5});
  EXPECT_TRUE(torch::allclose(m->matchedValues(fine, coarse), expected, 1e-5, 1e-6));
  const torch::Tensor a = m->affinities(fine, coarse);
  EXPECT_EQ(a.sizes(), (std::vector<int64_t>{2, 6, 4, 5}));
  EXPECT_TRUE(torch::allclose(a.sum(1), torch::ones({2, 4, 5}), 1e-5, 1e-6));
}

TEST(PatchMatching, ThreeByThreePatchesMatchTheEquationsPerImageOfTheBatch) {
  torch::manual_seed(2);
  CrossScalePatchMatching m(options(2, 2, 3));
  const torch::Tensor fine = torch::randn({2, 2, 4, 5}), coarse = torch::randn({2, 2, 2, 3});
  torch::NoGradGuard no_grad;
  const torch::Tensor expected = naiveMatchedValues(*m, fine, coarse, 3).to(torch::kFloat32);
  EXPECT_TRUE(torch::allclose(m->matchedValues(fine, coarse), expected, 1e-4, 1e-5))
      << (m->matchedValues(fine, coarse) - expected).abs().max().item<float>();
}

TEST(PatchMatching, StartsAsIdentityAndTrainsThroughTheZeroOutputConv) {
  torch::manual_seed(3);
  CrossScalePatchMatching m(options(4, 2, 3));
  const torch::Tensor fine = torch::randn({1, 4, 6, 8}), coarse = torch::randn({1, 4, 3, 4});
  const torch::Tensor y = m->forward(fine, coarse);
  EXPECT_TRUE(torch::equal(y, fine));  // W_z = 0 at initialisation
  y.pow(2).sum().backward();
  EXPECT_GT(m->out->weight.grad().abs().sum().item<float>(), 0.f);
}

TEST(PatchMatching, KeyStrideTakesKeysFromTheSubsampledMap) {
  torch::manual_seed(4);
  CrossScalePatchMatching strided(options(2, 2, 1, 2));
  const torch::Tensor fine = torch::randn({1, 2, 8, 8}), coarse = torch::randn({1, 2, 4, 5});
  torch::NoGradGuard no_grad;
  // ceil(4/2) x ceil(5/2) = 2 x 3 key positions.
  EXPECT_EQ(strided->affinities(fine, coarse).size(1), 6);
  CrossScalePatchMatching plain(options(2, 2, 1, 1));
  torch::nn::Module& dst = *plain;
  for (auto& p : dst.named_parameters()) p.value().copy_(strided->named_parameters()[p.key()]);
  const torch::Tensor pooled = torch::nn::functional::avg_pool2d(coarse, torch::nn::functional::AvgPool2dFuncOptions(2).ceil_mode(true));
  EXPECT_TRUE(torch::allclose(strided->matchedValues(fine, coarse), plain->matchedValues(fine, pooled), 1e-5, 1e-6));
}

TEST(PatchMatching, EvenPatchSizeIsRejected) { EXPECT_THROW(CrossScalePatchMatching(options(2, 2, 2)), std::exception); }

}  // namespace
}  // namespace riw::riwnet
