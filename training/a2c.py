"""A2C's update step for one agent: one gradient step of the actor and the critic on the
whole rollout (synchronous advantage actor-critic, n-step returns via GAE). A2C is the joint
agent; MA-A2C the mover/shooter split of MA-PPO, each agent paid its own reward."""

from __future__ import annotations

import torch
from torch.distributions import Categorical

from training.ppo import ActorCritic, Batch


class A2CAgent(ActorCritic):
    def update(self, batch: Batch, generator: torch.Generator) -> dict[str, float]:
        cfg = self.cfg
        # Advantages are not normalised (as in A2C): in a rollout without a kill they are
        # only the -5 shot cost, and normalised they taught "never shoot" within 30k steps
        # (measured; the entropy bonus then outweighs them until kills are seen).
        adv = batch.advantages
        dist = Categorical(logits=self.actor(batch.obs))
        entropy = dist.entropy().mean()
        policy_loss = -(dist.log_prob(batch.actions) * adv).mean() - cfg.entropy * entropy
        self._step(self.actor_opt, self.actor, policy_loss)
        value = self.critic(batch.obs).squeeze(-1)
        value_loss = 0.5 * ((value - batch.returns) ** 2).mean()
        self._step(self.critic_opt, self.critic, value_loss)
        return {"policy_loss": float(policy_loss.detach()),
                "value_loss": float(value_loss.detach()), "entropy": float(entropy.detach())}
