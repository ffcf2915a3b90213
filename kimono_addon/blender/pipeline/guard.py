"""The tab's Add Body Guard and Remove Body Guard as steps (``guard.body_guard``)."""
import bpy

from ..guard import body_guard, parts
from .errors import PipelineError


def add_body_guard(garment, body_name, offset=0.003, regions_only=False, exposed_only=True, ray_test=True,
                   viewport=body_guard.VIEWPORT, render=body_guard.RENDER):
    """Keep ``garment`` outside the mesh ``body_name`` (``body_guard.add_body_guard``): ``viewport``
    and ``render`` the ways evaluated there. (message, whether it is a warning): a warning when
    the fast guard was asked for and could not be made."""
    if not body_name:
        raise PipelineError("choose the body mesh the garment must stay outside of")
    body = bpy.data.objects.get(body_name)
    if body is None:
        raise PipelineError(f"no object named {body_name!r}")
    body_guard.add_body_guard(garment, body, offset, regions_only, exposed_only, ray_test, viewport, render)
    where = " in the joints' regions" if regions_only else ""
    if "FAST" in (viewport, render) and parts.MODIFIER not in garment.modifiers:
        return (f"{garment.name!r} kept outside {body.name!r}{where} by the exact guard only: the fast guard needs a "
                "body skinned by an Armature modifier and dressed in the garment"), True
    names = {key: name for key, name, _ in body_guard.WAY_ITEMS}
    return (f"{garment.name!r} kept {offset * 1000:.1f} mm outside {body.name!r}{where}: "
            f"{names[viewport].lower()} guard in the viewport, {names[render].lower()} in renders"), False


def remove_body_guard(garment):
    """Take the body guard off ``garment`` (``body_guard.remove_body_guard``); what was done."""
    body_guard.remove_body_guard(garment)
    return f"{garment.name!r} has no body guard now"
