<?xml version="1.0" encoding="UTF-8"?>
<testsuites name="diffeocert models/corridor.safetensors [corridor-safety]" tests="9" failures="0" errors="0" skipped="0" time="0.822913">
  <testsuite name="diffeocert models/corridor.safetensors [corridor-safety]" tests="9" failures="0" errors="0" skipped="0" time="0.822913">
    <properties>
      <property name="verdict" value="certified"/>
      <property name="explanation" value="every boundary point maps at distance &gt;= 2.4432950845938394"/>
      <property name="radius" value="2.4432950845938395"/>
      <property name="radius_mode" value="max (open ball of radius lower_bound)"/>
      <property name="model.path" value="models/corridor.safetensors"/>
      <property name="model.sha256" value="eccea0e5d64791de69f0a0bfddb52868c1bbc13f031760ad73e41f27ec5195ab"/>
      <property name="safe_set.source" value="scenario:corridor"/>
      <property name="safe_set.sha256" value="01d5cb39b263a8fab59e91a7139cb7df258a25abd167f6186f78e1ce50e01cdc"/>
      <property name="property_file.path" value="examples/corridor.property.yaml"/>
      <property name="property_file.sha256" value="8ba83ddbc87aa17aa4fcf1ed43890f7accf51e682b6169c6823bbbda1af5abf3"/>
      <property name="tool.version" value="0.1.0"/>
      <property name="schema" value="diffeocert.certificate/1"/>
    </properties>
    <testcase name="barrier" classname="diffeocert.models_corridor.corridor-safety.barrier" time="0.000000">
      <system-out>status: certified
statement: h = r^2 - |g(x) - c|^2: dh/dt + 2 lambda h = 2 lambda (r^2 - &lt;g(x) - c, g(x*) - c&gt;) &gt;= 0 for the exact flow (Prop. 1); the implemented f (LU solve) has |G f - lambda (z* - z)| &lt;= max_pushforward_residual lambda |z* - z| in every linear region, so dh/dt + 2 lambda h &gt;= min_barrier_margin lambda r^2
property: {
 &quot;max_pushforward_residual&quot;: 2.849060521260453e-13,
 &quot;method&quot;: &quot;region-enumeration&quot;,
 &quot;min_barrier_margin&quot;: -1.1396242085041818e-12,
 &quot;radius&quot;: 2.4432950845938395,
 &quot;statement&quot;: &quot;h = r^2 - |g(x) - c|^2: dh/dt + 2 lambda h = 2 lambda (r^2 - &lt;g(x) - c, g(x*) - c&gt;) &gt;= 0 for the exact flow (Prop. 1); the implemented f (LU solve) has |G f - lambda (z* - z)| &lt;= max_pushforward_residual lambda |z* - z| in every linear region, so dh/dt + 2 lambda h &gt;= min_barrier_margin lambda r^2&quot;,
 &quot;status&quot;: &quot;certified&quot;
}
</system-out>
    </testcase>
    <testcase name="boundary_clearance" classname="diffeocert.models_corridor.corridor-safety.boundary_clearance" time="0.013906">
      <system-out>status: certified
statement: min over the boundary of X_safe of |g(x) - c|, bounds exact up to proved rounding
lower_bound: 2.4432950845938394
upper_bound: 2.4432950846526241
radius: 2.4432950845938394
witness: {&quot;edge&quot;:8,&quot;t&quot;:1.0,&quot;value&quot;:2.4432950846271675,&quot;x_model&quot;:[0.75,0.25],&quot;x_world&quot;:[4.0,-4.0]}
property: {
 &quot;cut_pieces&quot;: 0,
 &quot;edges&quot;: 16,
 &quot;evaluations&quot;: 81,
 &quot;gap_closed&quot;: true,
 &quot;lower_bound&quot;: 2.4432950845938395,
 &quot;max_piece_rounding_bound&quot;: 3.3334115361481094e-11,
 &quot;method&quot;: &quot;exact-relu-sweep&quot;,
 &quot;pieces&quot;: 802,
 &quot;proved&quot;: true,
 &quot;refined_piece_layers_stable&quot;: 10,
 &quot;refined_piece_layers_unstable&quot;: 2,
 &quot;refined_pieces&quot;: 2,
 &quot;relative_gap&quot;: 2.4059530576684453e-11,
 &quot;relaxed_units&quot;: 1452,
 &quot;search&quot;: {
  &quot;evaluations&quot;: 81,
  &quot;found_by&quot;: &quot;sampling&quot;,
  &quot;role&quot;: &quot;cross-check&quot;,
  &quot;samples&quot;: 64,
  &quot;seconds&quot;: 6.381e-05,
  &quot;value&quot;: 2.4432950846271675,
  &quot;x_world&quot;: [
   4.0,
   -4.0
  ]
 },
 &quot;seconds&quot;: 0.013906173,
 &quot;splits&quot;: 726,
 &quot;statement&quot;: &quot;min over the boundary of X_safe of |g(x) - c|, bounds exact up to proved rounding&quot;,
 &quot;status&quot;: &quot;certified&quot;,
 &quot;upper_bound&quot;: 2.443295084652624,
 &quot;witness&quot;: {
  &quot;edge&quot;: 8,
  &quot;t&quot;: 1.0,
  &quot;value&quot;: 2.4432950846271675,
  &quot;x_model&quot;: [
   0.75,
   0.25
  ],
  &quot;x_world&quot;: [
   4.0,
   -4.0
  ]
 },
 &quot;worst_case_found_by&quot;: &quot;exact-relu-sweep (cross-checked by sampling)&quot;
}
</system-out>
    </testcase>
    <testcase name="center_preimage" classname="diffeocert.models_corridor.corridor-safety.center_preimage" time="0.000000">
      <system-out>status: certified
statement: g^{-1}(c) lies in the interior of X_safe
property: {
 &quot;detail&quot;: &quot;preimage of the centre lies in the interior of the safe set&quot;,
 &quot;enclosure_radius_world&quot;: 7.504860423056546e-06,
 &quot;preimage_model&quot;: [
  0.5,
  0.875
 ],
 &quot;preimage_world&quot;: [
  0.0,
  6.0
 ],
 &quot;statement&quot;: &quot;g^{-1}(c) lies in the interior of X_safe&quot;,
 &quot;status&quot;: &quot;certified&quot;
}
</system-out>
    </testcase>
    <testcase name="coverage" classname="diffeocert.models_corridor.corridor-safety.coverage" time="0.097219">
      <system-out>status: certified
statement: area(X&#39;) / area(X_safe) in [proved.lower, proved.upper] (value: their middle); polygon_value: X&#39; = g^{-1}(B(c, r)) as a polygon through its boundary curve
value: 0.9503770787762098
property: {
 &quot;area_safe_set&quot;: 160.0,
 &quot;area_x_prime&quot;: 152.0603326041936,
 &quot;max_chord&quot;: 0.012648957261345507,
 &quot;max_inverse_residual&quot;: 1.273656358612349e-14,
 &quot;polygon_area_x_prime&quot;: 152.06027170467743,
 &quot;polygon_is_simple&quot;: true,
 &quot;polygon_points&quot;: 13555,
 &quot;polygon_value&quot;: 0.950376698154234,
 &quot;proved&quot;: {
  &quot;area_x_prime_lower&quot;: 152.06033256960148,
  &quot;area_x_prime_upper&quot;: 152.0603326387857,
  &quot;lower&quot;: 0.9503770785600035,
  &quot;statement&quot;: &quot;lower &lt;= area(X&#39;) / area(X_safe) &lt;= upper, rounding included: summed over the linear regions of g (each cell&#39;s share of the ball&#39;s preimage in closed form, with its error bound), or pi r^2 for a map with det G = 1&quot;,
  &quot;upper&quot;: 0.9503770789924161
 },
 &quot;refinement_converged&quot;: true,
 &quot;seconds&quot;: 0.097218621,
 &quot;statement&quot;: &quot;area(X&#39;) / area(X_safe) in [proved.lower, proved.upper] (value: their middle); polygon_value: X&#39; = g^{-1}(B(c, r)) as a polygon through its boundary curve&quot;,
 &quot;status&quot;: &quot;certified&quot;,
 &quot;value&quot;: 0.9503770787762098
}
</system-out>
    </testcase>
    <testcase name="gate_min_coverage" classname="diffeocert.models_corridor.corridor-safety.gate_min_coverage" time="0.000000">
      <system-out>status: certified
statement: coverage area(X&#39;) / area(X_safe) &gt;= 0.95 (proved over the linear regions of g)
value: 0.9503770787762098
property: {
 &quot;detail&quot;: &quot;proved coverage &gt;= 95.03% &gt;= required 95.00%&quot;,
 &quot;limit&quot;: 0.95,
 &quot;method&quot;: &quot;gate&quot;,
 &quot;passed&quot;: true,
 &quot;proved_lower&quot;: 0.9503770785600035,
 &quot;proved_upper&quot;: 0.9503770789924161,
 &quot;statement&quot;: &quot;coverage area(X&#39;) / area(X_safe) &gt;= 0.95 (proved over the linear regions of g)&quot;,
 &quot;status&quot;: &quot;certified&quot;,
 &quot;value&quot;: 0.9503770787762098
}
</system-out>
    </testcase>
    <testcase name="gradient_flow" classname="diffeocert.models_corridor.corridor-safety.gradient_flow" time="0.016492">
      <system-out>status: certified
statement: S9: X&#39; is forward invariant under the natural gradient flow for every goal in X&#39; (certified by the identity below); the standard gradient flow of the same potential is searched for a boundary point and goal where it points outward
property: {
 &quot;evaluations&quot;: 2048,
 &quot;goal_radius_fraction&quot;: 0.99,
 &quot;gradient&quot;: {
  &quot;found_by&quot;: &quot;sampling&quot;,
  &quot;max_outward&quot;: 6.0829153668859055,
  &quot;statement&quot;: &quot;the gradient flow xdot = -lambda grad_x (1/2)|g(x) - g(x*)|^2 points out of X&#39; at the witness boundary point for the witness goal in X&#39;: X&#39; is not forward invariant under it (re-evaluate with eval/inverse)&quot;,
  &quot;status&quot;: &quot;violated&quot;,
  &quot;witness&quot;: {
   &quot;boundary_angle&quot;: 1.9911070626755623,
   &quot;boundary_model&quot;: [
    0.36973120152427263,
    0.008112921713829435
   ],
   &quot;boundary_residual&quot;: 1.3322676295501878e-15,
   &quot;boundary_world&quot;: [
    -2.084300775611638,
    -7.870193252578729
   ],
   &quot;goal_distance&quot;: 2.4188621337479006,
   &quot;goal_in_x_prime&quot;: true,
   &quot;goal_model&quot;: [
    0.12091882993567699,
    0.32310794031721
   ],
   &quot;goal_world&quot;: [
    -6.065298721029168,
    -2.8302729549246397
   ],
   &quot;outward&quot;: 6.08291536688591
  }
 },
 &quot;lambda&quot;: 1.0,
 &quot;method&quot;: &quot;boundary of X&#39; by the angle, x = g^{-1}(c + r (cos a, sin a)); the sup over goals with |z* - c| &lt;= rho r in closed form (w = A u / |A u|); dense batched samples of a (NLopt DIRECT-L and Ipopt with --full-search); the witness re-evaluated from scratch&quot;,
 &quot;natural_gradient&quot;: {
  &quot;max_outward_sampled&quot;: -0.0040952098579552605,
  &quot;max_outward_sampled_at_world&quot;: [
   -1.9005737788330093,
   4.03890125830547
  ],
  &quot;statement&quot;: &quot;on the boundary of X&#39;, g(x) - c = r u with |u| = 1, and the natural gradient flow satisfies G(x) xdot_model = lambda (z* - g(x)) (push-forward identity), so its outward normal component is n . xdot = -lambda (r^2 - &lt;z* - c, g(x) - c&gt;) / |D G(x)^T (g(x) - c)|; for every goal in X&#39; (|z* - c| &lt; r) Cauchy-Schwarz gives &lt;z* - c, g(x) - c&gt; &lt;= |z* - c| r &lt; r^2, and G(x) is invertible, so the component is negative at every boundary point for every goal: X&#39; is forward invariant (Nagumo). An identity of the exact flow; no rounding enters the argument&quot;,
  &quot;status&quot;: &quot;certified&quot;
 },
 &quot;seconds&quot;: 0.016492177,
 &quot;statement&quot;: &quot;S9: X&#39; is forward invariant under the natural gradient flow for every goal in X&#39; (certified by the identity below); the standard gradient flow of the same potential is searched for a boundary point and goal where it points outward&quot;,
 &quot;status&quot;: &quot;certified&quot;
}
</system-out>
    </testcase>
    <testcase name="lipschitz" classname="diffeocert.models_corridor.corridor-safety.lipschitz" time="0.695296">
      <system-out>status: certified
statement: over X&#39; = g^{-1}(B(c, r)): m &lt;= sigma(G(x)) &lt;= M; over conv(X_safe): sigma_max(G) &lt;= M_hull. Hence |g(x) - g(y)| &lt;= M_hull |x - y|, and |x - y| &lt;= |g(x) - g(y)| / m for x, y in X&#39; (the ball is convex)
property: {
 &quot;enumeration&quot;: {
  &quot;ambiguous_units&quot;: 97788,
  &quot;complete&quot;: true,
  &quot;fallback_regions&quot;: 0,
  &quot;flip_sets&quot;: 189476,
  &quot;flip_sets_precise&quot;: 106,
  &quot;max_jacobian_error&quot;: 5.464860842011898e-10
 },
 &quot;method&quot;: &quot;region-enumeration&quot;,
 &quot;regions&quot;: 26036,
 &quot;regions_x_prime&quot;: 14239,
 &quot;sampled&quot;: {
  &quot;kappa&quot;: 916.3111746178364,
  &quot;points&quot;: 4096,
  &quot;points_x_prime&quot;: 2540,
  &quot;sigma_max&quot;: 95.47194574446588,
  &quot;sigma_max_hull&quot;: 271.29363069850376,
  &quot;sigma_min&quot;: 0.29607150738028654,
  &quot;statement&quot;: &quot;what sampling alone says, for comparison (attained values on a 64 x 64 grid of the hull&#39;s bounding box, not bounds): sampling misses the thin regions where the extremes sit&quot;,
  &quot;velocity&quot;: 8.323545030774723,
  &quot;velocity_world&quot;: 133.17672049239556
 },
 &quot;seconds&quot;: 0.695296276,
 &quot;sigma_max&quot;: {
  &quot;lower_bound&quot;: 111.9478349838306,
  &quot;method&quot;: &quot;region-enumeration&quot;,
  &quot;statement&quot;: &quot;M = max over X&#39; of sigma_max(G(x)); proved: upper_bound&quot;,
  &quot;status&quot;: &quot;certified&quot;,
  &quot;upper_bound&quot;: 111.94783498420294,
  &quot;witness&quot;: {
   &quot;value&quot;: 111.94783498401013,
   &quot;x_model&quot;: [
    0.37080393198822303,
    0.24393603293115595
   ],
   &quot;x_world&quot;: [
    -2.0671370881884314,
    -4.097023473101505
   ]
  }
 },
 &quot;sigma_max_hull&quot;: {
  &quot;lower_bound&quot;: 313.67363538153023,
  &quot;method&quot;: &quot;region-enumeration&quot;,
  &quot;statement&quot;: &quot;M_hull = max over conv(X_safe) of sigma_max(G(x)); proved: upper_bound&quot;,
  &quot;status&quot;: &quot;certified&quot;,
  &quot;upper_bound&quot;: 313.6736353826842,
  &quot;witness&quot;: {
   &quot;value&quot;: 313.6736353820778,
   &quot;x_model&quot;: [
    0.4155170819613948,
    0.003828863793019499
   ],
   &quot;x_world&quot;: [
    -1.351726688617683,
    -7.938738179311688
   ]
  }
 },
 &quot;sigma_min&quot;: {
  &quot;lower_bound&quot;: 0.29607150737475985,
  &quot;method&quot;: &quot;region-enumeration&quot;,
  &quot;statement&quot;: &quot;m = min over X&#39; of sigma_min(G(x)); proved: lower_bound&quot;,
  &quot;status&quot;: &quot;certified&quot;,
  &quot;upper_bound&quot;: 0.29607150738549426,
  &quot;witness&quot;: {
   &quot;value&quot;: 0.29607150738028654,
   &quot;x_model&quot;: [
    0.4336753632121967,
    0.7551424357530083
   ],
   &quot;x_world&quot;: [
    -1.061194188604853,
    4.082278972048133
   ]
  }
 },
 &quot;statement&quot;: &quot;over X&#39; = g^{-1}(B(c, r)): m &lt;= sigma(G(x)) &lt;= M; over conv(X_safe): sigma_max(G) &lt;= M_hull. Hence |g(x) - g(y)| &lt;= M_hull |x - y|, and |x - y| &lt;= |g(x) - g(y)| / m for x, y in X&#39; (the ball is convex)&quot;,
 &quot;status&quot;: &quot;certified&quot;,
 &quot;structural_mu&quot;: 0.0005371526335443259,
 &quot;structural_nu&quot;: 8090.998610632532
}
</system-out>
    </testcase>
    <testcase name="stability" classname="diffeocert.models_corridor.corridor-safety.stability" time="0.000000">
      <system-out>status: certified
statement: |x(t) - x*| &lt;= kappa e^{-lambda t} |x0 - x*| for x0, x* in X&#39; (Thm 1(3)), kappa = M_hull / m
property: {
 &quot;kappa&quot;: {
  &quot;lower_bound&quot;: 1059.4522862111055,
  &quot;upper_bound&quot;: 1059.4522862534157
 },
 &quot;kappa_structural&quot;: 15062755.17490293,
 &quot;lambda&quot;: 1.0,
 &quot;method&quot;: &quot;region-enumeration&quot;,
 &quot;statement&quot;: &quot;|x(t) - x*| &lt;= kappa e^{-lambda t} |x0 - x*| for x0, x* in X&#39; (Thm 1(3)), kappa = M_hull / m&quot;,
 &quot;status&quot;: &quot;certified&quot;
}
</system-out>
    </testcase>
    <testcase name="velocity" classname="diffeocert.models_corridor.corridor-safety.velocity" time="0.000000">
      <system-out>status: certified
statement: sup over x, x* in X&#39; of |f(x, x*)|, f = lambda G(x)^{-1} (g(x*) - g(x)), proved per linear region as lambda (r + max |g(x) - c|) / sigma_min; paper_bound = 2 lambda r / mu_g (Thm 1(2), Cor. 1)
upper_bound: 8.967824465574007
property: {
 &quot;attained&quot;: {
  &quot;found_by&quot;: &quot;extreme-points&quot;,
  &quot;goal_world&quot;: [
   -2.44293756288209,
   -7.886384894230082
  ],
  &quot;value&quot;: 8.957730664480197,
  &quot;value_world&quot;: 143.32369063168315,
  &quot;x_world&quot;: [
   6.000362314928077,
   4.018824505481112
  ]
 },
 &quot;finite_time&quot;: {
  &quot;lower_bound&quot;: 0.008932731929484036,
  &quot;lower_bound_world&quot;: 0.14292371087174452,
  &quot;statement&quot;: &quot;finite-time flow f = lambda G^{-1} (z* - z) / |z* - z| (S8): lambda / M &lt;= |f| &lt;= lambda / m&quot;,
  &quot;upper_bound&quot;: 3.37756243032946,
  &quot;upper_bound_world&quot;: 54.04099888527138
 },
 &quot;lambda&quot;: 1.0,
 &quot;method&quot;: &quot;region-enumeration&quot;,
 &quot;paper_bound&quot;: 9097.209738960428,
 &quot;paper_bound_world&quot;: 145555.3558233669,
 &quot;statement&quot;: &quot;sup over x, x* in X&#39; of |f(x, x*)|, f = lambda G(x)^{-1} (g(x*) - g(x)), proved per linear region as lambda (r + max |g(x) - c|) / sigma_min; paper_bound = 2 lambda r / mu_g (Thm 1(2), Cor. 1)&quot;,
 &quot;status&quot;: &quot;certified&quot;,
 &quot;upper_bound&quot;: 8.967824465574006,
 &quot;upper_bound_world&quot;: 143.48519144918416
}
</system-out>
    </testcase>
  </testsuite>
</testsuites>
