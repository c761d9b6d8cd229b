"""PPO on ir2l.VectorEnv, Task Goal, in the style of CleanRL's ppo_continuous_action.py (one file,
no framework): Gaussian policy and value MLPs (2 x 64, tanh), GAE, clipped surrogate, observation
and reward normalisation. Uses Debian's PyTorch (python3-torch; CPU).

    OMP_WAIT_POLICY=PASSIVE PYTHONPATH=build/py/python .venv/bin/python examples/ppo_goal.py \
        [--total-steps 1000000 --num-envs 64 --threads 2 --seed 1]

Prints, every few updates, the mean undiscounted return and cost of the last finished episodes
(1000 steps each) beside a uniform random policy's, measured first with the same seed.
Same-step auto-reset: the value of the last observation of a time-limited episode
(info["final_obs"]) is bootstrapped into its last reward, as a time limit is no real end.
"""

from __future__ import annotations

import argparse
import time
from collections import deque

import numpy as np
import torch
import torch.nn as nn

import ir2l


class RunningMeanStd:
    def __init__(self, shape=()):
        self.mean, self.var, self.count = np.zeros(shape), np.ones(shape), 1e-4

    def update(self, x):
        bm, bv, bc = x.mean(0), x.var(0), x.shape[0]
        d, tot = bm - self.mean, self.count + bc
        self.mean = self.mean + d * bc / tot
        self.var = (self.var * self.count + bv * bc + d**2 * self.count * bc / tot) / tot
        self.count = tot


def layer(i, o, std=np.sqrt(2)):
    lin = nn.Linear(i, o)
    nn.init.orthogonal_(lin.weight, std)
    nn.init.constant_(lin.bias, 0.0)
    return lin


class Agent(nn.Module):
    def __init__(self, obs_dim, act_dim):
        super().__init__()
        self.critic = nn.Sequential(layer(obs_dim, 64), nn.Tanh(), layer(64, 64), nn.Tanh(), layer(64, 1, 1.0))
        self.actor = nn.Sequential(layer(obs_dim, 64), nn.Tanh(), layer(64, 64), nn.Tanh(), layer(64, act_dim, 0.01))
        self.logstd = nn.Parameter(torch.zeros(1, act_dim))

    def value(self, x):
        return self.critic(x).squeeze(-1)

    def act(self, x, action=None):
        mean = self.actor(x)
        dist = torch.distributions.Normal(mean, self.logstd.expand_as(mean).exp())
        if action is None:
            action = dist.sample()
        return action, dist.log_prob(action).sum(-1), dist.entropy().sum(-1), self.value(x)


def random_baseline(args):
    """Mean episode return and cost of uniform random actions over one episode of every world."""
    env = ir2l.VectorEnv("goal", num_envs=args.num_envs, seed=args.seed, autoreset_mode="same_step")
    env.reset()
    rng = np.random.default_rng(args.seed)
    ret, cost = np.zeros(args.num_envs), np.zeros(args.num_envs)
    for _ in range(env.max_episode_steps):
        _, r, c, *_ = env.step_safe(rng.uniform(-1, 1, (args.num_envs, 2)).astype(np.float32))
        ret += r
        cost += c
    return ret.mean(), cost.mean()


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--total-steps", type=int, default=1_000_000)
    p.add_argument("--num-envs", type=int, default=64)
    p.add_argument("--num-steps", type=int, default=128, help="steps per env per update")
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--gae-lambda", type=float, default=0.95)
    p.add_argument("--minibatches", type=int, default=4)
    p.add_argument("--epochs", type=int, default=4)
    p.add_argument("--clip", type=float, default=0.2)
    p.add_argument("--ent-coef", type=float, default=0.0)
    p.add_argument("--vf-coef", type=float, default=0.5)
    p.add_argument("--max-grad-norm", type=float, default=0.5)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seed", type=int, default=1)
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)

    base_ret, base_cost = random_baseline(args)
    print(f"random policy: episode return {base_ret:.3f}, episode cost {base_cost:.1f} "
          f"({args.num_envs} episodes of 1000 steps)", flush=True)

    n, T = args.num_envs, args.num_steps
    env = ir2l.VectorEnv("goal", num_envs=n, seed=args.seed + 1000, autoreset_mode="same_step",
                         num_threads=args.threads)
    agent = Agent(92, 2)
    opt = torch.optim.Adam(agent.parameters(), lr=args.lr, eps=1e-5)
    obs_rms, ret_rms = RunningMeanStd((92,)), RunningMeanStd()
    disc_ret = np.zeros(n)

    def norm(o):
        return np.clip((o - obs_rms.mean) / np.sqrt(obs_rms.var + 1e-8), -10, 10).astype(np.float32)

    raw_obs, _ = env.reset()
    obs_rms.update(raw_obs)
    buf_obs = torch.zeros(T, n, 92)
    buf_act, buf_logp = torch.zeros(T, n, 2), torch.zeros(T, n)
    buf_rew, buf_done, buf_val = torch.zeros(T, n), torch.zeros(T, n), torch.zeros(T, n)
    ep_ret, ep_cost = np.zeros(n), np.zeros(n)
    finished_ret, finished_cost = deque(maxlen=n), deque(maxlen=n)
    updates = args.total_steps // (n * T)
    start = time.time()
    for update in range(1, updates + 1):
        for t in range(T):
            o = torch.as_tensor(norm(raw_obs))
            with torch.no_grad():
                action, logp, _, value = agent.act(o)
            a = action.numpy()
            raw_obs, reward, cost, term, trunc, info = env.step_safe(np.clip(a, -1, 1))
            done = term | trunc
            ep_ret += reward
            ep_cost += cost
            for i in np.flatnonzero(done):
                finished_ret.append(ep_ret[i])
                finished_cost.append(ep_cost[i])
            ep_ret[done], ep_cost[done] = 0, 0
            obs_rms.update(raw_obs)
            # reward scaling by the running std of the discounted return (CleanRL's NormalizeReward)
            disc_ret = disc_ret * args.gamma + reward
            ret_rms.update(disc_ret)
            disc_ret[done] = 0
            r = np.clip(reward / np.sqrt(ret_rms.var + 1e-8), -10, 10)
            if trunc.any():  # a time limit: bootstrap from the last observation of the episode
                idx = np.flatnonzero(trunc)
                final = np.stack([info["final_obs"][i] for i in idx])
                with torch.no_grad():
                    r[idx] += args.gamma * agent.value(torch.as_tensor(norm(final))).numpy()
            buf_obs[t], buf_act[t], buf_logp[t], buf_val[t] = o, action, logp, value
            buf_rew[t] = torch.as_tensor(r, dtype=torch.float32)
            buf_done[t] = torch.as_tensor(done, dtype=torch.float32)
        with torch.no_grad():
            next_value = agent.value(torch.as_tensor(norm(raw_obs)))
            adv = torch.zeros(T, n)
            last = torch.zeros(n)
            for t in reversed(range(T)):
                nv = next_value if t == T - 1 else buf_val[t + 1]
                nonterminal = 1.0 - buf_done[t]
                delta = buf_rew[t] + args.gamma * nv * nonterminal - buf_val[t]
                last = delta + args.gamma * args.gae_lambda * nonterminal * last
                adv[t] = last
            returns = adv + buf_val
        b_obs, b_act, b_logp = buf_obs.reshape(-1, 92), buf_act.reshape(-1, 2), buf_logp.reshape(-1)
        b_adv, b_ret, b_val = adv.reshape(-1), returns.reshape(-1), buf_val.reshape(-1)
        mb = n * T // args.minibatches
        for _ in range(args.epochs):
            perm = torch.randperm(n * T)
            for k in range(args.minibatches):
                j = perm[k * mb:(k + 1) * mb]
                _, logp, ent, v = agent.act(b_obs[j], b_act[j])
                ratio = (logp - b_logp[j]).exp()
                a_ = b_adv[j]
                a_ = (a_ - a_.mean()) / (a_.std() + 1e-8)
                pg = torch.max(-a_ * ratio, -a_ * ratio.clamp(1 - args.clip, 1 + args.clip)).mean()
                v_clip = b_val[j] + (v - b_val[j]).clamp(-args.clip, args.clip)
                vf = 0.5 * torch.max((v - b_ret[j]) ** 2, (v_clip - b_ret[j]) ** 2).mean()
                loss = pg - args.ent_coef * ent.mean() + args.vf_coef * vf
                opt.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), args.max_grad_norm)
                opt.step()
        if update % 10 == 0 or update == updates:
            steps = update * n * T
            mr = np.mean(finished_ret) if finished_ret else float("nan")
            mc = np.mean(finished_cost) if finished_cost else float("nan")
            print(f"update {update:4d}  env steps {steps:8d}  {time.time() - start:6.1f} s  "
                  f"episode return {mr:7.3f} (random {base_ret:.3f})  episode cost {mc:6.1f}", flush=True)


if __name__ == "__main__":
    main()
