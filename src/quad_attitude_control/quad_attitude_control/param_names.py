"""
Parameter rejections that say which parameter: a mixin for the project's rclpy nodes.

rclpy's own rejections do not always name it: "Wrong parameter type, expected 'Type.DOUBLE'
got 'Type.STRING'", and "Invalid access to undeclared parameter(s): []" (rclpy fills that list
from a generator it has already consumed). `class MyNode(NamedParameterErrors, Node)` makes
every rejection of `ros2 param set` (the parameter services call set_parameters_atomically)
start with the parameter's name when the reason does not already contain it, and an
undeclared name is named in the exception.
"""
from rcl_interfaces.msg import SetParametersResult
from rclpy.exceptions import ParameterNotDeclaredException


def named(result, names):
    """Return `result` (a SetParametersResult) with `names` in its reason if it is a refusal."""
    if result.successful or any(n in result.reason for n in names):
        return result
    return SetParametersResult(successful=False,
                               reason=f"{', '.join(names)}: {result.reason}")


class NamedParameterErrors:
    """Mixin before rclpy's Node: parameter refusals and undeclared names say which name."""

    def _refuse_undeclared(self, parameter_list):
        if getattr(self, '_allow_undeclared_parameters', False):
            return
        unknown = [p.name for p in parameter_list if not self.has_parameter(p.name)]
        if unknown:
            raise ParameterNotDeclaredException(unknown)

    def set_parameters_atomically(self, parameter_list):
        """As Node.set_parameters_atomically; a refusal names the parameters."""
        self._refuse_undeclared(parameter_list)
        result = super().set_parameters_atomically(parameter_list)
        return named(result, [p.name for p in parameter_list])

    def set_parameters(self, parameter_list):
        """As Node.set_parameters; each refusal names its parameter."""
        self._refuse_undeclared(parameter_list)
        results = super().set_parameters(parameter_list)
        return [named(r, [p.name]) for r, p in zip(results, parameter_list)]
