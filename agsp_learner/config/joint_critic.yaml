# Module critics see every leg's action of the step (centralized critic, decentralized shared
# actor): Q(o_i, a_i, a_i+1, ..., a_i+N-1). See results/README.md for why.
critic: joint
