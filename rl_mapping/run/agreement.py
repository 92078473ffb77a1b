"""Where an imitating student and its teacher part ways (ours; a diagnostic for algo=dagger).

`python -m rl_mapping.run.agreement <run dir> <teacher> [--flyer teacher|student|greedy]
[--maps 64] [env keys as key=value]` flies held-out maps with the teacher or the student at
the controls and reports, each step, whether the student's most likely move is the teacher's
label there: in all, in the first 10 steps, where the teacher goes straight on (its label is
its previous label) and where it turns, with the 4×4 confusion of labels and the student's
moves, the return of whoever flew, and what its moves did (onto new cells, onto cells stood
on before, or failed). The teacher always plans from the moves actually made
(its collision memory notes them), as it does in DAgger.
"""

from __future__ import annotations

import argparse

import torch
from omegaconf import OmegaConf

from rl_mapping.compose import validate
from rl_mapping.config import ConfigError, EnvConfig
from rl_mapping.env.mapping_env import MappingEnv
from rl_mapping.env.seeding import eval_episode
from rl_mapping.eval_config import PolicyConfig
from rl_mapping.learners.acting import act
from rl_mapping.learners.loading import load_agent
from rl_mapping.policies.registry import make_policy

FLYERS = ("teacher", "student", "greedy")  # greedy: the student, flying by its argmax


def agreement(net, teacher, env_cfg: EnvConfig, maps: int = 64, flyer: str = "teacher") -> dict:
    """Fly `maps` held-out maps (one batch) with `flyer` at the controls; → {"steps": {kind:
    (steps, share where the student's argmax is the label)}, "confusion": [label][move] counts,
    "return": mean return of the flyer}."""
    if flyer not in FLYERS:
        raise ValueError(f"flyer={flyer!r} is not allowed: one of {FLYERS}")
    env = MappingEnv(env_cfg, maps)
    env.reset(seed=0, episodes=[eval_episode(i) for i in range(maps)])
    if hasattr(teacher, "reset"):
        teacher.reset(env)
    memory = getattr(teacher, "bumps", None)
    A = env_cfg.num_actions
    counts: dict[str, list[int]] = {k: [0, 0] for k in ("all", "first 10", "straight", "turn")}
    confusion = torch.zeros(A, A, dtype=torch.long)
    previous = torch.full((maps,), -1)
    total = torch.zeros(maps, dtype=torch.float64)
    # what the flyer's steps did: landed on a cell new to it, on one stood on before, or failed
    landed = torch.zeros(maps, env.size**2, dtype=torch.bool)
    landed.scatter_(1, env.cell_index()[:, None], True)
    moves = {k: torch.zeros(maps) for k in ("new", "again", "failed")}
    for t in range(env.episode_length):
        obs = env.observe()
        label = teacher(env)
        with torch.no_grad():
            guess = net(obs)[0].argmax(1)
        agree = guess == label
        kinds = {
            "all": torch.ones(maps, dtype=torch.bool),
            "first 10": torch.full((maps,), t < 10),
            "straight": (label == previous) & (t >= 10),
            "turn": (label != previous) & (previous >= 0) & (t >= 10),
        }
        for kind, mask in kinds.items():
            counts[kind][0] += int(mask.sum())
            counts[kind][1] += int((mask & agree).sum())
        confusion.index_put_((label, guess), torch.ones(maps, dtype=torch.long), accumulate=True)
        previous = label
        if flyer == "teacher":
            actions = label
        else:
            with torch.no_grad():
                actions = act(net, obs, env.action_noise(), greedy=flyer == "greedy")
            if memory is not None:
                memory.record(env, actions)
        before = env.cell_index()
        total += env.step(actions)[0].double()
        after = env.cell_index()
        new = ~landed.gather(1, after[:, None])[:, 0]
        moves["new"] += new.float()
        moves["failed"] += (after == before).float()
        moves["again"] += (~new & (after != before)).float()
        landed.scatter_(1, after[:, None], True)
    return {
        "steps": {k: (n, agreed / n if n else float("nan")) for k, (n, agreed) in counts.items()},
        "confusion": confusion.tolist(),
        "return": float(total.mean()),
        "returns_10_50": [float(q) for q in total.quantile(torch.tensor([0.1, 0.5]).double())],
        "moves": {k: float(v.mean()) for k, v in moves.items()},
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run", help="the student's run dir or checkpoint")
    parser.add_argument("teacher", help="a policy name (rl_mapping.policies.registry)")
    parser.add_argument("--flyer", default="teacher", choices=FLYERS)
    parser.add_argument("--maps", type=int, default=64)
    parser.add_argument("--carry-on", action="store_true", help="a sweep teacher's carry_on")
    parser.add_argument("env", nargs="*", help="env keys as key=value, e.g. visited_channel=true")
    args = parser.parse_intermixed_args(argv)
    if not 1 <= args.maps <= 2**31:
        parser.error(f"--maps {args.maps} is not allowed: an integer in [1, 2**31]")
    env_cfg = parse_env(args.env)
    # PolicyConfig checks the name and carry_on (only a sweep carries on), naming them
    teacher = make_policy(args.teacher, PolicyConfig(args.teacher, carry_on=args.carry_on))
    net, _, _ = load_agent(args.run, env_cfg, "cpu", key="run")
    net.eval()
    result = agreement(net, teacher, env_cfg, args.maps, args.flyer)
    low, median = result["returns_10_50"]
    print(
        f"{args.flyer} flies {args.maps} held-out maps: return {result['return']:.2f} "
        f"(10th percentile {low:.1f}, median {median:.1f})"
    )
    m = result["moves"]
    print(
        f"  an episode's moves: {m['new']:.1f} onto new cells, {m['again']:.1f} onto cells "
        f"stood on before, {m['failed']:.1f} failed (a building)"
    )
    for kind, (n, share) in result["steps"].items():
        print(f"  {kind:10s} {n:6d} steps: the student's argmax is the label on {share:.1%}")
    print("  confusion (rows: the teacher's label, columns: the student's argmax):")
    for row in result["confusion"]:
        print("   ", " ".join(f"{c:6d}" for c in row))


def parse_env(pairs: list[str]) -> EnvConfig:
    """["visited_channel=true", "size=10"] → that EnvConfig, typed and range-checked by its
    schema as Hydra's overrides are: a bad key, type or value exits with one line naming it."""
    try:
        return validate(OmegaConf.from_dotlist(pairs), EnvConfig)
    except ConfigError as err:
        message = str(err)  # the schema's checks name env.<key> already, its merge only <key>
        raise SystemExit(message if message.startswith("env.") else f"env.{message}") from None


if __name__ == "__main__":
    from rl_mapping.run.runs import exit_codes

    with exit_codes():  # a bad teacher, run or env: one line, exit 2
        main()
