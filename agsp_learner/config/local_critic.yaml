# The thesis's module critic Q(o_i, a_i): each module's critic sees its own action only. On
# ant4 it never left the standing optimum within 300k steps (docs/experiments.md); the
# default joint critic also sees the other legs' actions of the step.
critic: local
