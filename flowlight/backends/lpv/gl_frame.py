"""The lpv's resident frame on GL, :class:`GLLpvFrame`: the flow's device frame
(:class:`~flowlight.backends.gl.frame.GLFrame`) of the scene without its albedo, drawn
by a flow GL backend of its own on the lpv backend's context (the objects into T, the
scene's emission plus the scratchpad's points: no bounce), then one pass onto the lpv's
atlas (``shaders/lpv/frame_injection.frag``): each exposed face's direct light by the
exact traversal (``flow/frame.glsl``, the flow's rule), its b = albedo * r into E and
into its directional part D, the lpv's further bounce, and J = (K0 E, K1 D) with T
beside E, which the lpv iteration then reads. Under the geometry volume
(``occlusion="geometry"``) the frame's first assemble and every one after the objects
moved rebuild Phi on the device from that T (:meth:`GLLpvBackend.build_geometry`), and
the accumulated frame starts from V = J (:meth:`start`).

The flow backend holds the flow's layout (its T and E textures, and the albedo's; its
own light pair stays dark and is never stepped): the memory of a flow simulation of the
grid besides the lpv's. Made by :meth:`GLLpvBackend.resident_frame` (float32, the lpv's only
precision on GL). Per frame the host sends only :mod:`flowlight.model.frame`'s records,
through the flow backend's transfer function.
"""

from __future__ import annotations

import numpy as np

from flowlight.backends.base import ResidentFrame
from flowlight.backends.gl import context
from flowlight.backends.gl import GLBackend, GLOptions
from flowlight.backends.gl.frame import MAX_LIGHTS, MAX_OBJECTS, bind_fields
from flowlight.model.atlas import from_atlas
from flowlight.model.config import FlowConfig
from flowlight.model.frame import LIGHT_WIDTH, frame_defines
from flowlight.model.scene import Scene

import moderngl


class GLLpvFrame(ResidentFrame):
    """The lpv's frame on the GL lpv backend (see the module)."""

    def __init__(self, backend, scene: Scene, *, further_bounces: bool = False):
        super().__init__(backend, scene, further_bounces=further_bounces)
        lpv = self.backend
        self.ctx = ctx = lpv.ctx
        flow_config = FlowConfig(scene.dims, scene.channels, kernel=2 * scene.dims)
        bare = scene if scene.albedo is None else scene.replace(albedo=None)  # its emission pass: no bounce
        self._flow = GLBackend(bare, flow_config, GLOptions(context=ctx, pack="off"))
        self._frame = self._flow.resident_frame(bare)
        self._made: list = []
        flow = self._flow
        with ctx:
            self._albedo = None
            if scene.albedo is not None:
                self._albedo = flow.to_device(flow.layout.to_texels(np.asarray(scene.albedo, np.float32)))
            textures = [ctx.texture(lpv.size, 4, dtype="f4") for _ in range(scene.channels + 1)]
            for texture in textures:
                texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
            self._injection, self._et = textures[:-1], textures[-1]
            self._fbo = ctx.framebuffer(color_attachments=textures)
            defines = dict(flow.defines(scene), MAX_LIGHTS=MAX_LIGHTS, MAX_OBJECTS=MAX_OBJECTS, LPV_COLS=lpv.cols,
                           **frame_defines())
            if scene.albedo is not None:
                defines["ALBEDO"] = True
            if further_bounces:
                defines["FURTHER"] = True
            self._program = context.program(ctx, "lpv/cover.vert", "lpv/frame_injection.frag", defines)
            for name in ("K0", "K1", "Y0", "c00", "c0a"):
                if name in self._program:
                    self._program[name].value = float(lpv.config.weight(name))
            # the whole atlas of the lpv: the flow's cover covers its own tiles in use, which
            # on the lpv's atlas (other tile columns, no gutter tiles) may leave slices out
            quad = ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], np.float32).tobytes())
            self._vao = ctx.vertex_array(self._program, [(quad, "2f", "in_position")])
            self._lights = flow.to_device(np.zeros((MAX_LIGHTS, LIGHT_WIDTH), np.float32))
            self._nlights = 0
            self._made += [self._fbo, self._vao, quad, self._lights]
            lpv.adopt(self, scene, self._et, self._injection)
        self._geometry = lpv.config.occlusion == "geometry"
        self._moved = True
        """Whether T may have changed since Phi was built (the objects moved)."""

    # ------------------------------------------------------------------ records in
    def set_lights(self, records: np.ndarray) -> None:
        self._frame.set_lights(records)  # checks the count
        records = np.asarray(records, np.float32).reshape(-1, LIGHT_WIDTH)
        rows = np.zeros((MAX_LIGHTS, LIGHT_WIDTH), np.float32)
        rows[: len(records)] = records
        with self.ctx:
            self._flow.to_device(rows, self._lights)
        self._nlights = len(records)

    def set_objects(self, records: np.ndarray, objects) -> None:
        if self._frame.set_objects(records, objects):  # new objects written into T (unchanged ones are not)
            self._moved = True

    def set_scratch(self, cells: np.ndarray, colours: np.ndarray) -> None:
        self._frame.set_scratch(cells, colours)

    # ------------------------------------------------------------------ passes
    def assemble(self) -> None:
        """The flow's emission pass (E), then the lpv's injection onto its atlas."""
        self._frame.assemble()
        lpv, flow = self.backend, self._flow
        lpv.note_frame_write()
        with self.ctx:
            fields = {"transmittance": flow.field("transmittance"), "emission": flow.field("emission")}
            if self._albedo is not None:
                fields["albedo"] = self._albedo
            if self.further_bounces:
                fields["coefficients"] = lpv.light_textures()
            bind_fields(self._program, fields, self._lights, self._nlights)
            outer = self.ctx.fbo
            self.ctx.disable(moderngl.BLEND | moderngl.DEPTH_TEST | moderngl.CULL_FACE)
            self._fbo.use()
            self._vao.render(moderngl.TRIANGLE_STRIP)
            if self._geometry and self._moved:
                lpv.build_geometry()
                self._moved = False
            flow.restore_framebuffer(outer)

    def start(self) -> int:
        """The accumulated frame's start on the device (DESIGN.md "The accumulated frame"
        step 3): the coefficients dark under the cell rule, J under the geometry volume;
        returns the iterations the frame owes before its N: 1 (that one makes J), 0."""
        self.backend.note_frame_write()
        if self._geometry:
            self.backend.start_from_injection()
            return 0
        self.backend.clear()
        return 1

    def finish(self) -> None:
        with self.ctx:
            self.ctx.finish()

    # ------------------------------------------------------------------ reads
    def _read(self, texture) -> np.ndarray:
        """An RGBA texture of the lpv's atlas as grid + (4,)."""
        width, height = self.backend.size
        rows = np.frombuffer(texture.read(), np.float32).reshape(height, width, 4)
        return from_atlas(rows, self.scene.shape, self.backend.cols) if self.scene.dims == 3 else rows.copy()

    def read_emission(self) -> np.ndarray:
        with self.ctx:
            return np.ascontiguousarray(self._read(self._et)[..., 1 : 1 + self.scene.channels])

    def read_transmittance(self) -> np.ndarray:
        with self.ctx:
            return np.ascontiguousarray(self._read(self._et)[..., 0])

    def read_injection(self) -> np.ndarray:
        """J of the frame, ``grid + (C, d + 1)`` float32 (tests)."""
        m = self.scene.dims + 1
        with self.ctx:
            return np.stack([self._read(t)[..., :m] for t in self._injection], axis=-2)

    def read_directional(self) -> np.ndarray:
        """D of the frame's lit faces, ``grid + (C, d)`` (numpy axis order): J's
        directional part over K1 (GL keeps no D of its own: within an ulp of it)."""
        j = self.read_injection().astype(np.float64)
        return (j[..., :0:-1] / float(self.backend.config.weight("K1"))).astype(np.float32)

    def read_geometry(self) -> np.ndarray:
        """Phi of the frame's T, ``(2d,) + grid`` float32, the face offsets in the rule's
        order (tests); a FlowlightError under the cell rule."""
        return self.backend.read_face_transmission()

    def direct_cells(self) -> np.ndarray:
        return self._frame.direct_cells()

    def release(self) -> None:
        lpv = self.backend
        if self.ctx is None:
            return
        if lpv.ctx is not None:  # else the context went with the backend, and every object with it
            with self.ctx:
                if lpv.resident is self:
                    lpv.detach()
                for obj in self._made:
                    obj.release()
                for texture in self._albedo or ():
                    texture.release()
            self._frame.release()
            self._flow.release()
        self._made, self.ctx = [], None
