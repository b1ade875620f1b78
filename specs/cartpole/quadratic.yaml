# CartPole with a quadratic barrier on the pole angle (Nilaksh et al., ICRA 2024, Sec. IV-A).
# phi = 12 deg = 0.2095 rad is CartPole-v1's own failure angle. With gamma = 1 and analytic hdot
# this is exactly the paper's closed form:  r' = 1 + a * ((phi^2 - theta^2) - 2 * theta * omega).
env: CartPole-v1
barriers:
  - name: pole_angle
    type: quadratic
    indices: [2]            # theta (CartPole observation: x, x_dot, theta, theta_dot)
    velocity_indices: [3]   # theta_dot, for the analytic dh/dt
    bounds: [[-0.2095, 0.2095]]
    delta: {a: 1.0}
    gamma: 1.0
    hdot: analytic
