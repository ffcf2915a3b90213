"""The tab's Automatic Thresholds, Regions and Powers: one call each into ``pipeline.fit``."""
import bpy

from ..garment import active_with_targets
from ..pipeline import fit as fit_step


class _ChooseOperator:
    bl_options = {"REGISTER", "UNDO"}
    choose = None

    @classmethod
    def poll(cls, context):
        return active_with_targets(context) is not None

    def execute(self, context):
        try:
            chosen = type(self).choose(context.object)
        except ValueError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, chosen)
        return {"FINISHED"}


class KIMONO_OT_auto_thresholds(_ChooseOperator, bpy.types.Operator):
    """Set each joint's threshold to the value that predicts its examples best when each is left out in turn"""

    bl_idname = "kimono.auto_thresholds"
    bl_label = "Automatic Thresholds"
    choose = staticmethod(fit_step.auto_thresholds)


class KIMONO_OT_auto_regions(_ChooseOperator, bpy.types.Operator):
    """Where joint regions overlap (an elbow's inside its shoulder's), split each vertex's weight
    between them anew, as best predicts each example when it is left out in turn"""

    bl_idname = "kimono.auto_regions"
    bl_label = "Automatic Regions"
    choose = staticmethod(fit_step.auto_regions)


class KIMONO_OT_auto_powers(_ChooseOperator, bpy.types.Operator):
    """Set each joint's Shape-Aware power to the value that predicts its examples best when each is left out in turn"""

    bl_idname = "kimono.auto_powers"
    bl_label = "Automatic Powers"
    choose = staticmethod(fit_step.auto_powers)


classes = (KIMONO_OT_auto_thresholds, KIMONO_OT_auto_powers, KIMONO_OT_auto_regions)
