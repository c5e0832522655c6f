"""A camera's image with a blackout (``camera_blackout``)."""

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import ImageRgba8U

__all__ = ["CameraBlackout"]


class CameraBlackout(LeafSystem):
    """A camera's image with a blackout: while a ``camera_blackout`` is active the image is
    black (RGB 0, opaque), the same size.

    .. pydrake_system::

        name: CameraBlackout
        input_ports:
        - image
        output_ports:
        - image
    """

    def __init__(self, faults: list):
        super().__init__()
        self._faults = list(faults)
        self._image = self.DeclareAbstractInputPort(
            name="image", model_value=AbstractValue.Make(ImageRgba8U()))
        self.DeclareAbstractOutputPort(name="image",
                                       alloc=lambda: AbstractValue.Make(ImageRgba8U()),
                                       calc=self._calc)

    def get_input_port_image(self):
        return self._image

    def get_output_port_image(self):
        return self.get_output_port(0)

    def _calc(self, context, output):
        image = self._image.Eval(context)
        if not any(f.active(context.get_time()) for f in self._faults):
            output.set_value(image)
            return
        black = ImageRgba8U(image.width(), image.height())
        black.mutable_data[:, :, 3] = 255
        output.set_value(black)
