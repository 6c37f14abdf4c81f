"""SB3 vec envs of PettingZoo games through SuperSuit (:mod:`.build`), and the adapter that makes SuperSuit's
vec env honour SB3's VecEnv contract (:mod:`.supersuit_adapter`)."""

from wrappers.vec.build import make_team_vec_env, make_vec_env, spaces_differ

__all__ = ["make_team_vec_env", "make_vec_env", "spaces_differ"]
